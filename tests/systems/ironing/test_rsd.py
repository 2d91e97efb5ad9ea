"""The RSD baseline: the minimum surface radius of Marton et al. 2010."""

from __future__ import annotations

import numpy as np
import pytest

from systems.ironing import rsd as mut


def _cylinder(R: float, density: float = 4e5, seed: int = 0):
    """A full cylinder along x, uniformly sampled at ``density`` points per m²."""
    rng = np.random.default_rng(seed)
    n = int(density * 2 * np.pi * R * 0.24)
    th = rng.uniform(-np.pi, np.pi, n)
    a = rng.uniform(-0.12, 0.12, n)
    pts = np.c_[a, R * np.sin(th), R * np.cos(th)]
    inner = np.abs(a) < 0.08
    return pts, inner


@pytest.mark.parametrize("R", [0.025, 0.035, 0.05, 0.1])
def test_rsd_min_radius_of_a_cylinder_is_its_radius(R):
    pts, inner = _cylinder(R)
    res = mut.rsd_descriptor(pts)
    assert abs(np.median(res.r_min[inner]) / R - 1.0) < 0.05
    assert np.percentile(np.abs(res.r_min[inner] / R - 1.0), 90) < 0.1


def test_rsd_of_a_sphere_and_a_plane():
    rng = np.random.default_rng(2)
    R = 0.06
    v = rng.normal(size=(40000, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v = v[v[:, 2] > 0.3]
    res = mut.rsd_descriptor(R * v, up=(0, 0, 1))
    inner = v[:, 2] > 0.6
    assert abs(np.median(res.r_min[inner]) / R - 1.0) < 0.05
    plane = np.c_[rng.uniform(0, 0.3, (5000, 2)), np.zeros(5000)]
    res = mut.rsd_descriptor(plane, mut.RsdParams(plane_radius_m=0.15))
    np.testing.assert_allclose(res.r_min[np.isfinite(res.r_min)], 0.15)


def test_rsd_is_capped_and_radius_grows_with_r():
    """A larger cylinder gives a larger radius, never above the plane radius."""
    params = mut.RsdParams(plane_radius_m=0.08)
    meds = []
    for R in (0.03, 0.06, 0.2):
        pts, inner = _cylinder(R, 2e5)
        r_min = mut.rsd_descriptor(pts, params).r_min
        assert np.nanmax(r_min) <= 0.08 + 1e-12
        meds.append(np.median(r_min[inner]))
    assert meds[0] < meds[1] <= meds[2]
    assert meds[2] == pytest.approx(0.08)


def test_rsd_params_and_input_checks():
    with pytest.raises(ValueError, match="band"):
        mut.RsdParams(low_m=0.05, high_m=0.01)
    with pytest.raises(ValueError):
        mut.RsdParams(search_radius_m=-1.0)
    with pytest.raises(ValueError, match="normals"):
        mut.compute_rsd_min_radius(np.zeros((3, 3)), np.zeros((2, 3)))
    assert mut.rsd_descriptor(np.zeros((0, 3))).r_min.shape == (0,)
