"""A 0.5 m towel hanging from two corners: small strain, finite for 10 s, load = weight."""

import numpy as np
import pytest

from systems.cloth.colliders import Colliders
from systems.cloth.garments import GARMENTS
from systems.cloth.grasp import Pinch, tethers
from systems.cloth.model import build_model
from systems.cloth.solver import step
from systems.cloth.state import ClothParams, ClothState


def test_towel_hanging_from_two_corners():
    model = build_model([GARMENTS["towel"]])
    uv = model.mesh.uv
    x = np.column_stack([uv[:, 0], np.zeros(len(uv)), 1.5 + uv[:, 1] - 0.25])
    state = ClothState.at_rest(model, x)
    corners = np.array([np.argmin(np.linalg.norm(uv - c, axis=1))
                        for c in ([-0.25, 0.25], [0.25, 0.25])])
    ti, ta, tl = tethers(model, state.rest_length, corners)
    pinch = Pinch(0, corners, x[corners].copy(), 1e6, tether_i=ti, tether_a=ta,
                  tether_length=tl)
    params = ClothParams()
    for _ in range(1000):  # 10 s
        res = step(model, state, params, Colliders.empty(), None, 0.01, pinches=(pinch,),
                   X_WF=np.eye(4)[None])
        state = res.state
    assert np.all(np.isfinite(state.positions))
    d = model.distance
    length = np.linalg.norm(state.positions[d.i] - state.positions[d.j], axis=1)
    strain = np.abs(length / d.rest_length - 1)
    assert strain.mean() < 0.02
    boundary = model.mesh.boundary_mask()
    assert strain[boundary[d.i] & boundary[d.j]].mean() < 0.02
    assert np.abs(state.velocities).max() < 0.05, "at rest"
    weight = model.garment_mass_kg(0) * 9.81
    assert res.pinch_load_N[0] == pytest.approx([0, 0, -weight], abs=0.03 * weight)
