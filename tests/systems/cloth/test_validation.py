"""Bad parameters fail with a clear message; a NaN in the state names garment and step."""

from dataclasses import replace

import numpy as np
import pytest

from systems.cloth.colliders import Box, Colliders
from systems.cloth.fabrics import TERRY_TOWEL, Fabric
from systems.cloth.garments import GARMENTS, GarmentSpec
from systems.cloth.model import build_model
from systems.cloth.solver import step
from systems.cloth.state import ClothParams, ClothState


def test_negative_mass_is_refused():
    with pytest.raises(ValueError, match=r"terry_towel\.mass_per_area_kg_m2 must be > 0"):
        replace(TERRY_TOWEL, mass_per_area_kg_m2=-0.5)


def test_negative_compliance_is_refused():
    with pytest.raises(ValueError, match=r"bending_compliance_per_Nm must be >= 0, got -1"):
        Fabric("x", 0.2, 0.001, 1e-4, 1e-3, -1.0, 0.5, 0.4)
    with pytest.raises(ValueError, match="stretch_compliance"):
        replace(TERRY_TOWEL, stretch_compliance_m_per_N=-1e-3)


def test_zero_size_is_refused():
    with pytest.raises(ValueError, match=r"towel\.size_m\[1\] must be > 0, got 0"):
        replace(GARMENTS["towel"], size_m=(0.5, 0.0))
    with pytest.raises(ValueError, match="kind must be one of"):
        GarmentSpec("sock", "sock", (0.1, 0.2), TERRY_TOWEL, (1, 1, 1, 1), 0.01)


def test_bad_solver_params_are_refused():
    with pytest.raises(ValueError, match="substeps must be >= 1, got 0"):
        ClothParams(substeps=0)
    with pytest.raises(ValueError, match="damping_per_s"):
        ClothParams(damping_per_s=-1.0)


def test_nan_in_state_raises_naming_garment_and_step():
    model = build_model([GARMENTS["osawa_circle"], GARMENTS["osawa_rectangle"]])
    params = ClothParams()
    state = ClothState.at_rest(model, model.mesh.rest_positions + np.array([0, 0, 1.0]))
    for _ in range(3):
        state = step(model, state, params, Colliders.empty(), None, 0.01).state
    x = state.positions.copy()
    x[model.garment_slice(1).start + 5, 2] = np.nan
    state = replace(state, positions=x)
    with pytest.raises(ValueError, match=r"not finite at the start of step 3 .*garment\(s\) "
                                         r"1 \(osawa_rectangle\)"):
        step(model, state, params, Colliders.empty(), None, 0.01)


def test_bad_dt_and_pose_are_refused():
    model = build_model([GARMENTS["osawa_circle"]])
    state = ClothState.at_rest(model)
    with pytest.raises(ValueError, match="dt must be > 0"):
        step(model, state, ClothParams(), Colliders.empty(), None, 0.0)
    with pytest.raises(ValueError, match="X_WS must be"):
        step(model, state, ClothParams(), Colliders.empty(), np.eye(4)[None], 0.01)
    table = Colliders.from_shapes([Box((1.0, 1.0, 0.1), name="table")])
    squashed = np.diag([1.0, 1.0, 0.5, 1.0])[None]
    with pytest.raises(ValueError, match=r"X_WS\[0\] \(table\) is not a rigid transform"):
        step(model, state, ClothParams(), table, squashed, 0.01)
