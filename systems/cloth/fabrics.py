"""Fabric parameters: areal mass, thickness, XPBD compliances, damping, friction.

Compliances are the inverse of material stiffnesses, so they do not depend on the mesh
resolution; `systems.cloth.constraints` scales them per constraint:

* stretch / shear: ``α = compliance · 3 L² / (A₁ + A₂)`` for an edge of rest length L between
  triangles of rest areas A₁, A₂ (a spring carrying a third of the area of each triangle),
  where ``compliance = 1 / (E·t)`` in m/N is the inverse membrane stiffness;
* bending: ``α = compliance · (A₁ + A₂) / (3 |e|²)`` for the dihedral angle across edge e
  (the discrete-shells weight), where ``compliance = 1 / B`` in 1/(N·m) is the inverse
  bending rigidity.

Values are typical of the literature, not of one measured sample:
areal masses from fabric specifications (jersey 150–200 g/m², terry 400–600 g/m²,
denim 12–14 oz/yd² ≈ 400–470 g/m², wool/rayon suiting ≈ 200 g/m²); bending rigidities
from Kawabata KES-FB2 ranges (B ≈ 0.02 gf·cm²/cm for light knits up to ≈ 0.5 for denim;
1 gf·cm²/cm = 9.81e-5 N·m); membrane stiffnesses from low-strain tensile moduli (knits ≈
10³ N/m, wovens 10⁴ N/m and more); cloth-on-laminate friction 0.3–0.6.
"""

from __future__ import annotations

from dataclasses import dataclass

from systems.cloth.validation import check_nonnegative, check_positive


@dataclass(frozen=True)
class Fabric:
    """Material of one garment.

    Attributes:
        name: label used in messages.
        mass_per_area_kg_m2: areal density ρ_A (kg/m²).
        thickness_m: cloth thickness t (m); particle centres stay t/2 from rigid surfaces.
        stretch_compliance_m_per_N: 1/(E·t) along warp and weft (m/N); 0 = inextensible.
        shear_compliance_m_per_N: inverse in-plane shear stiffness (m/N).
        bending_compliance_per_Nm: 1/B, inverse bending rigidity (1/(N·m)).
        friction_static: μ_s of this cloth on a rigid surface (combined with the surface's).
        friction_kinetic: μ_k <= μ_s.
    """

    name: str
    mass_per_area_kg_m2: float
    thickness_m: float
    stretch_compliance_m_per_N: float
    shear_compliance_m_per_N: float
    bending_compliance_per_Nm: float
    friction_static: float
    friction_kinetic: float

    def __post_init__(self) -> None:
        check_positive(f"{self.name}.mass_per_area_kg_m2", self.mass_per_area_kg_m2)
        check_positive(f"{self.name}.thickness_m", self.thickness_m)
        check_nonnegative(f"{self.name}.stretch_compliance_m_per_N",
                          self.stretch_compliance_m_per_N)
        check_nonnegative(f"{self.name}.shear_compliance_m_per_N", self.shear_compliance_m_per_N)
        check_nonnegative(f"{self.name}.bending_compliance_per_Nm",
                          self.bending_compliance_per_Nm)
        check_nonnegative(f"{self.name}.friction_static", self.friction_static)
        check_nonnegative(f"{self.name}.friction_kinetic", self.friction_kinetic)
        if self.friction_kinetic > self.friction_static:
            raise ValueError(f"{self.name}.friction_kinetic ({self.friction_kinetic}) must not "
                             f"exceed friction_static ({self.friction_static})")


COTTON_JERSEY = Fabric("cotton_jersey", 0.18, 0.0006, 1.0e-3, 1.0e-2, 5.0e5, 0.45, 0.35)
"""Single jersey knit (T-shirts): 180 g/m², B ≈ 2e-6 N·m, E·t ≈ 1000 N/m."""

TERRY_TOWEL = Fabric("terry_towel", 0.50, 0.004, 2.5e-4, 5.0e-3, 5.0e4, 0.60, 0.50)
"""Cotton terry (towels): 500 g/m², 4 mm pile, B ≈ 2e-5 N·m, E·t ≈ 4000 N/m (woven ground)."""

DENIM = Fabric("denim", 0.42, 0.0008, 5.0e-5, 2.0e-3, 2.0e4, 0.45, 0.35)
"""Cotton twill 12–14 oz/yd² (jeans): 420 g/m², B ≈ 5e-5 N·m, E·t ≈ 20 000 N/m."""

WOOL_RAYON = Fabric("wool_rayon", 0.20, 0.0005, 3.0e-4, 5.0e-3, 1.7e5, 0.40, 0.30)
"""Wool/rayon suiting blend (skirts): 200 g/m², B ≈ 6e-6 N·m, E·t ≈ 3000 N/m."""

COTTON_PIQUE = Fabric("cotton_pique", 0.22, 0.0008, 7.0e-4, 8.0e-3, 2.5e5, 0.45, 0.35)
"""Cotton piqué knit (polo shirts): 220 g/m², B ≈ 4e-6 N·m."""

COTTON_POPLIN = Fabric("cotton_poplin", 0.12, 0.0003, 1.0e-4, 3.0e-3, 1.0e6, 0.40, 0.30)
"""Light plain-weave cotton (the flat cut pieces): 120 g/m², B ≈ 1e-6 N·m."""

FABRICS: dict[str, Fabric] = {
    f.name: f for f in (COTTON_JERSEY, TERRY_TOWEL, DENIM, WOOL_RAYON, COTTON_PIQUE, COTTON_POPLIN)
}
