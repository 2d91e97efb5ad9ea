"""The inspectors on rendered cloth scenes with known truth (issue 5: "garment placed fully
inside, hanging over the door rim, lying on the floor, nothing: each inspector gives the right
answer, and its grasp point lies on the garment (label image)").

Each case is the washer station with one garment settled by the cloth model where the case
puts it (``stations.cloth_setup``: placements ``drum``, ``door_rim``, ``floor``, ``basket``),
rendered by its webcams and compared with the same station rendered without garments
(`diagrams.washer_inspection`). Truth: the cloth's particles (``cloth.ground_truth``) and
the label images.
"""

import numpy as np
import pytest
from pydrake.multibody.parsing import ModelDirectives, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from diagrams.washer_inspection import (
    DRUM_CAMERA,
    FLOOR_CAMERA,
    case_scenario,
    distance_to_garment_m,
    inspect_scene,
    on_garment,
)
from stations.cloth_setup import default_collider_poses, washer_opening
from stations.packages import make_parser
from stations.scenario import ScenarioError, load_scenario
from stations.station import make_station
from systems.cloth.garments import GARMENTS
from systems.cloth.scene_graph_colliders import colliders_from_scene_graph
from systems.cloth.washer_scenes import WasherOpening, drop_on_floor
from systems.inspection import STATUS_OK, DrumParams, inspect_drum, inspect_floor
from systems.inspection.floor_roi import floor_in_front_of_washer, floor_roi

# (case, garment, seed): the grey skirt over the grey gasket is the hardest door-rim case.
SCENES = {"inside": ("t_shirt", 1), "door_rim": ("skirt", 3), "floor": ("polo", 1),
          "nothing": ("towel", 0)}


@pytest.fixture(scope="module")
def scenes():
    return {case: inspect_scene(case, kind, seed) for case, (kind, seed) in SCENES.items()}


@pytest.fixture(scope="module")
def env():
    """The washer station's plant (no cloth, no cameras), its cloth colliders and washer."""
    scenario = case_scenario("nothing")
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant,
                           make_parser(plant))
    plant.Finalize()
    scene = colliders_from_scene_graph(scene_graph.model_inspector())
    X_WS = default_collider_poses(plant, scene_graph, scene.geometry_ids)
    return scene.colliders, X_WS, washer_opening(plant, plant.CreateDefaultContext())


@pytest.fixture(scope="module")
def washer(env):
    return env[2]


def _garment_pixels(scene, camera, mask=None):
    label = scene.views[camera].label
    on = np.isin(label, scene.garment_labels)
    return int((on if mask is None else on & mask).sum())


def test_inside_the_drum_neither_inspector_sees_an_item(scenes, washer):
    scene = scenes["inside"]
    assert washer.inside_drum(scene.particles_W).all()  # truth: fully inside
    assert _garment_pixels(scene, DRUM_CAMERA) > 500  # and the drum camera sees it
    assert scene.drum_report.status == STATUS_OK, scene.drum_report.reason
    assert not scene.drum_report.item_outside, scene.drum_report.reason
    assert scene.floor_report.status == STATUS_OK and not scene.floor_report.item_fallen


def test_over_the_door_rim_the_drum_inspector_finds_it_with_a_grasp_on_it(scenes, washer):
    scene = scenes["door_rim"]
    p_O = washer.to_O(scene.particles_W)
    assert (p_O[:, 0] > 0).sum() > 20 and washer.inside_drum(scene.particles_W).sum() > 20
    report = scene.drum_report
    assert report.status == STATUS_OK and report.item_outside, report.reason
    assert on_garment(scene.views[DRUM_CAMERA], report.grasp_rc, scene.garment_labels)
    assert distance_to_garment_m(report.grasp_W, scene.particles_W) < 0.04
    # The grasp point is where the garment crosses the rim: on the door plane (as the tag
    # puts it, within its pose error), low on it.
    g_O = washer.to_O(report.grasp_W[None])[0]
    assert abs(g_O[0]) < 0.005 and g_O[2] < 0
    assert washer.opening_radius_m <= np.hypot(g_O[1], g_O[2]) <= washer.opening_radius_m + 0.07
    # Not on the floor: the floor inspector says nothing, though its camera sees the garment.
    assert _garment_pixels(scene, FLOOR_CAMERA) > 300
    assert scene.floor_report.status == STATUS_OK
    assert not scene.floor_report.item_fallen, scene.floor_report.reason


def test_on_the_gasket_alone_the_grey_skirt_is_barely_seen(scenes):
    """§2.2 as written looks at the gasket's annulus only: there the grey skirt on the grey
    gasket changes under 1 % of the ROI, at the edge of the 0.5 % an item needs (0.40 % on
    renders with the shell's crease notches, 0.56 % without). The strip of the washer's
    face below the gasket shows the skirt several times over."""
    scene = scenes["door_rim"]
    view = scene.views[DRUM_CAMERA]
    annulus_only = DrumParams(roi_margin_m=0.002, roi_beyond_outer_m=0.0)
    report = inspect_drum(view.rgb, scene.references[DRUM_CAMERA], view.intrinsics,
                          view.X_WC, annulus_only)
    assert report.status == STATUS_OK
    assert report.item_area_frac < 2 * annulus_only.min_item_area_frac, report.reason
    assert scene.drum_report.item_outside
    assert scene.drum_report.item_area_frac > 5 * max(report.item_area_frac, 1e-3)


def test_without_its_floor_area_the_floor_check_mistakes_the_hanging_garment(scenes):
    scene = scenes["door_rim"]
    view = scene.views[FLOOR_CAMERA]
    whole = inspect_floor(view.rgb, scene.references[FLOOR_CAMERA], view.intrinsics, view.X_WC)
    assert whole.item_fallen  # §2.3 on the whole image sees the garment on the washer's face
    assert _garment_pixels(scene, FLOOR_CAMERA, scene.floor_roi) == 0  # the area excludes it


def test_on_the_floor_the_floor_inspector_finds_it_with_a_grasp_on_it(scenes, washer):
    scene = scenes["floor"]
    p = scene.particles_W
    # truth: lying on the floor (a folded polo with its collar ply settles up to ~4 cm thick)
    assert np.median(p[:, 2]) < 0.05 and p[:, 2].max() < 0.2
    assert np.median(washer.to_O(p)[:, 0]) > 0.05  # in front of the washer
    report = scene.floor_report
    assert report.status == STATUS_OK and report.item_fallen, report.reason
    assert on_garment(scene.views[FLOOR_CAMERA], report.grasp_rc, scene.garment_labels)
    assert distance_to_garment_m(report.grasp_W, p) < 0.03
    assert abs(report.grasp_W[2]) < 1e-9
    assert scene.drum_report.status == STATUS_OK
    assert not scene.drum_report.item_outside, scene.drum_report.reason


def test_with_nothing_at_the_washer_both_say_nothing(scenes, washer):
    scene = scenes["nothing"]
    assert len(scene.particles_W) and not washer.inside_drum(scene.particles_W).any()
    assert _garment_pixels(scene, FLOOR_CAMERA, scene.floor_roi) == 0
    assert scene.drum_report.status == STATUS_OK and not scene.drum_report.item_outside
    assert scene.floor_report.status == STATUS_OK and not scene.floor_report.item_fallen


def test_the_floor_area_lies_in_front_of_the_washer(scenes, washer):
    from pydrake.math import RigidTransform

    corners = floor_in_front_of_washer(RigidTransform(washer.X_WO))
    c_O = washer.to_O(corners)
    assert np.allclose(corners[:, 2], 0.0)
    assert np.allclose(sorted(set(np.round(c_O[:, 0], 6))), [0.10, 0.40])
    view = scenes["floor"].views[FLOOR_CAMERA]
    roi = floor_roi(view.intrinsics, view.X_WC, corners)
    assert np.array_equal(roi, scenes["floor"].floor_roi) and 2000 < roi.sum() < roi.size / 2
    behind = corners + np.array([0.0, -3.0, 0.0])  # behind the floor camera (it looks to +y)
    with pytest.raises(ValueError, match="behind the camera"):
        floor_roi(view.intrinsics, view.X_WC, behind)
    with pytest.raises(ValueError, match="far > near"):
        floor_in_front_of_washer(RigidTransform(washer.X_WO), ahead_m=(0.3, 0.1))


def test_the_seed_draws_the_pose_and_the_same_seed_the_same_scene(env, washer):
    colliders, X_WS, _ = env
    centre = washer.to_W(np.array([[0.2, 0.0, 0.0]]))[0, :2]

    def drop(seed):
        return drop_on_floor(GARMENTS["hand_towel"], colliders, X_WS, 0.0, centre, seed=seed,
                             settle_s=0.05).state.positions

    a, b = drop(1), drop(2)
    assert np.array_equal(a, drop(1))
    assert np.linalg.norm(a.mean(0) - b.mean(0)) > 0.005 or np.abs(a - b).max() > 0.05
    scenario = case_scenario("floor", "polo", 3)
    assert scenario.random_seed == 3 and scenario.garments[0].kind == "polo"
    assert scenario.cameras[DRUM_CAMERA].label and scenario.cameras[FLOOR_CAMERA].label


def test_bad_cases_placements_and_washers_are_rejected(washer):
    with pytest.raises(ValueError, match="unknown case"):
        case_scenario("under_the_sofa")
    with pytest.raises(ValueError, match="unknown garment"):
        case_scenario("floor", "sock")
    with pytest.raises(ScenarioError, match="unknown placement 'attic'"):
        load_scenario(scenario_text="{garments: [{kind: towel, placement: attic}]}")
    two = case_scenario("inside")
    two.garments[0].count = 2
    with pytest.raises(ValueError, match="placement 'drum' takes one garment"):
        make_station(two)
    with pytest.raises(ValueError, match="drum centre must lie on O's −x axis"):
        WasherOpening(washer.X_WO, washer.p_WD + np.array([0.0, 0.0, 0.1]))
    with pytest.raises(ValueError, match="narrower than the drum"):
        WasherOpening(washer.X_WO, washer.p_WD, opening_radius_m=0.3)
