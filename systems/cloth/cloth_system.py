"""``ClothSystem``: the XPBD cloth as a Drake ``LeafSystem`` inside the station.

A thin wrapper of :func:`systems.cloth.solver.step`. Each period (the station's cloth step)
an unrestricted update reads the rigid world from the scene graph's ``QueryObject`` (the
collider poses, the grippers' finger frames, the iron's soleplate) and the plant's contact
results (the iron's pressing force), pinches or releases cloth where a gripper closes or
opens, irons where the soleplate presses hard enough, and advances the cloth. The coupling is
one-way: rigid bodies move the cloth; the cloth does not push back on the plant.

The garments are registered with the scene graph as deformable geometry (a thin volume shell,
`systems.cloth.render_shell`), one per garment with its own colour and render label, and the
``configuration`` output feeds their vertex positions to the scene graph, so every
``RgbdSensor`` sees the cloth in colour, depth and labels.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    FrameId,
    GeometryConfigurationVector,
    GeometryInstance,
    IllustrationProperties,
    Mesh,
    PerceptionProperties,
    QueryObject,
    RenderLabel,
    Rgba,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem

from systems.cloth.grasp import GripperGeometry, Pinch, close_gripper
from systems.cloth.ironing import Soleplate, iron_press
from systems.cloth.model import ClothModel
from systems.cloth.render_shell import GarmentShell, build_shell, shell_vertices, write_vtk
from systems.cloth.scene_graph_colliders import collider_poses, colliders_from_scene_graph
from systems.cloth.solver import step
from systems.cloth.state import ClothParams, ClothState

CLOTH_LABEL_BASE = 100  # render label of garment k is CLOTH_LABEL_BASE + k


@dataclass(frozen=True)
class ClothGripper:
    """A gripper the cloth knows about.

    ``pinch_frame`` is the cloth grasp frame G (`systems.cloth.grasp`) on the gripper body at
    zero opening; ``finger_frames`` the scene-graph frames of its moving fingers, whose
    positions along G's y axis give the current opening (for one moving finger, the fixed
    finger is G's y = 0 plane).
    """

    name: str
    body_frame: FrameId
    X_BG: np.ndarray  # (4, 4)
    finger_frames: tuple[FrameId, ...]
    geometry: GripperGeometry = field(default_factory=GripperGeometry)
    closed_below_m: float = 0.012  # fingers closer than this pinch what is between them
    open_above_m: float = 0.018  # ... and release it when they open past this


@dataclass(frozen=True)
class ClothIron:
    """The iron: its body's scene-graph frame, the soleplate frame I in it (+z away from
    the board), the board's top surface pose X_WB, and the iron body's index in the plant
    (to read its contact force)."""

    body_frame: FrameId
    X_BI: np.ndarray
    X_WB: np.ndarray
    body_index: int
    soleplate: Soleplate = field(default_factory=Soleplate)


@dataclass(frozen=True)
class ClothAux:
    """What the cloth remembers besides particle positions and velocities."""

    rest_length: np.ndarray
    rest_angle: np.ndarray
    pinches: tuple[Pinch, ...]
    openings_m: tuple[float, ...]
    X_WS_prev: np.ndarray | None
    X_WF_prev: np.ndarray | None
    step_count: int
    pressed: np.ndarray
    slips: int = 0
    self_pairs: object = None  # the solver's self-collision Verlet list (a cache)


@dataclass(frozen=True)
class ClothGroundTruth:
    """Simulation-only truth for scoring: positions (N, 3), labels, pinched particles per
    gripper, and the wrinkle field (per particle, the largest rest bending angle around it,
    rad: 0 where the cloth was ironed or never wrinkled)."""

    positions: np.ndarray
    garment_id: np.ndarray
    part: np.ndarray
    attached: dict[str, np.ndarray] = field(default_factory=dict)
    wrinkle_field: np.ndarray = field(default_factory=lambda: np.zeros(0))
    slips: int = 0


class ClothSystem(LeafSystem):
    """The station's cloth.

    .. pydrake_system::

        name: ClothSystem
        input_ports:
        - query_object
        - contact_results
        - <gripper>.grip_force
        output_ports:
        - configuration
        - positions
        - attached
        - ground_truth
    """

    def __init__(
        self,
        model: ClothModel,
        initial_state: ClothState,
        params: ClothParams,
        scene_graph: SceneGraph,
        *,
        grippers: tuple[ClothGripper, ...] = (),
        iron: ClothIron | None = None,
        time_step: float = 0.01,
        initial_pinches: tuple[Pinch, ...] = (),
        scene_truth: dict | None = None,
        name: str = "cloth",
    ):
        super().__init__()
        if not time_step > 0:
            raise ValueError(f"ClothSystem: time_step must be > 0, got {time_step}")
        self.set_name(name)
        self._model, self._params, self._dt = model, params, float(time_step)
        self._grippers, self._iron = grippers, iron
        self._scene_truth = dict(scene_truth or {})
        self._scene = colliders_from_scene_graph(scene_graph.model_inspector())
        self._shells, self._source_id, self._geometry_ids = self._register(scene_graph, name)

        n = model.n_particles
        self._particles = self.DeclareDiscreteState(
            np.concatenate([initial_state.positions.ravel(), initial_state.velocities.ravel()]))
        aux = ClothAux(
            initial_state.rest_length.copy(), initial_state.rest_angle.copy(),
            tuple(initial_pinches), tuple(np.inf for _ in grippers), None, None,
            initial_state.step_count, np.zeros(n, dtype=bool))
        self._aux = self.DeclareAbstractState(AbstractValue.Make(aux))
        self._query = self.DeclareAbstractInputPort(
            "query_object", AbstractValue.Make(QueryObject()))
        self._contacts = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._grip_force = [
            self.DeclareVectorInputPort(f"{g.name}.grip_force", 1) for g in grippers]
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._dt, 0.0, self._update)

        state_ticket = {self.all_state_ticket()}
        self.DeclareAbstractOutputPort(
            "configuration", lambda: AbstractValue.Make(GeometryConfigurationVector()),
            self._calc_configuration, prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort("positions", 3 * n, self._calc_positions,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareAbstractOutputPort(
            "attached", lambda: AbstractValue.Make({}), self._calc_attached,
            prerequisites_of_calc={self.abstract_state_ticket(self._aux)})
        self.DeclareAbstractOutputPort(
            "ground_truth", lambda: AbstractValue.Make(ClothGroundTruth(
                np.zeros((0, 3)), np.zeros(0), np.zeros(0))),
            self._calc_ground_truth, prerequisites_of_calc=state_ticket)

    # -- set-up ------------------------------------------------------------------------------
    def _register(self, scene_graph: SceneGraph, name: str):
        model = self._model
        self._vtk_dir = tempfile.TemporaryDirectory(prefix="cloth_shell_")
        source_id = scene_graph.RegisterSource(name)
        shells, ids = [], []
        for k, garment in enumerate(model.garments):
            shell = build_shell(model.mesh, k, model.thickness)
            rest = shell_vertices(model.mesh.rest_positions[shell.particles], shell.triangles,
                                  model.thickness[shell.particles])
            path = write_vtk(Path(self._vtk_dir.name) / f"garment_{k}.vtk", rest,
                             shell.tetrahedra)
            instance = GeometryInstance(RigidTransform(), Mesh(str(path)),
                                        f"{name}::{garment.name}_{k}")
            colour = Rgba(*garment.rgba)
            perception = PerceptionProperties()
            perception.AddProperty("phong", "diffuse", colour)
            perception.AddProperty("label", "id", RenderLabel(CLOTH_LABEL_BASE + k))
            instance.set_perception_properties(perception)
            illustration = IllustrationProperties()
            illustration.AddProperty("phong", "diffuse", colour)
            instance.set_illustration_properties(illustration)
            ids.append(scene_graph.RegisterDeformableGeometry(
                source_id, scene_graph.world_frame_id(), instance, 1.0))
            shells.append(shell)
        return tuple(shells), source_id, tuple(ids)

    @property
    def source_id(self):
        """Connect ``configuration`` to ``scene_graph.get_source_configuration_port(this)``."""
        return self._source_id

    @property
    def model(self) -> ClothModel:
        return self._model

    @property
    def shells(self) -> tuple[GarmentShell, ...]:
        return self._shells

    @property
    def grippers(self) -> tuple[ClothGripper, ...]:
        return self._grippers

    @property
    def scene_truth(self) -> dict:
        """The generated scene's ground truth (`systems.cloth.scenes.Scene.ground_truth`:
        e.g. ``layers`` and ``fold_edges_W`` of a folded garment), for scoring only."""
        return self._scene_truth

    def render_label(self, garment: int) -> int:
        return CLOTH_LABEL_BASE + garment

    # -- state access ------------------------------------------------------------------------
    def cloth_state(self, context) -> ClothState:
        """The current cloth state (positions, velocities, rest values) of ``context``."""
        xv = context.get_discrete_state(self._particles).get_value()
        aux = context.get_abstract_state(self._aux).get_value()
        n = self._model.n_particles
        return ClothState(xv[: 3 * n].reshape(n, 3).copy(), xv[3 * n :].reshape(n, 3).copy(),
                          aux.rest_length, aux.rest_angle, aux.step_count,
                          float(context.get_time()), self_pairs=aux.self_pairs)

    def _frame_pose(self, query, frame_id: FrameId) -> np.ndarray:
        return query.GetPoseInWorld(frame_id).GetAsMatrix4()

    def _gripper_frames(self, query) -> tuple[np.ndarray, tuple[float, ...]]:
        X_WF, openings = [], []
        for g in self._grippers:
            X_WB = self._frame_pose(query, g.body_frame)
            X_WG = X_WB @ g.X_BG
            y_W = X_WG[:3, 1]
            ys = [float(np.dot(self._frame_pose(query, f)[:3, 3] - X_WG[:3, 3], y_W))
                  for f in g.finger_frames]
            if len(ys) == 1:
                ys = [0.0, ys[0]]
            openings.append(abs(ys[1] - ys[0]))
            X_WG = X_WG.copy()
            X_WG[:3, 3] += 0.5 * (ys[0] + ys[1]) * y_W  # G midway between the pads
            X_WF.append(X_WG)
        return np.array(X_WF).reshape(-1, 4, 4), tuple(openings)

    def _iron_force_N(self, contacts: ContactResults) -> float:
        n_W = self._iron.X_WB[:3, 2]
        total = 0.0
        for i in range(contacts.num_point_pair_contacts()):
            info = contacts.point_pair_contact_info(i)
            if self._iron.body_index in (int(info.bodyA_index()), int(info.bodyB_index())):
                total += abs(float(np.dot(info.contact_force(), n_W)))
        return total

    # -- the update ------------------------------------------------------------------------
    def _update(self, context, state) -> None:
        cloth = self.cloth_state(context)
        aux = context.get_abstract_state(self._aux).get_value()
        query = self._query.Eval(context)
        X_WS = collider_poses(query, self._scene.geometry_ids)
        X_WF, openings = self._gripper_frames(query)
        pinches = list(aux.pinches)
        for k, g in enumerate(self._grippers):
            was, now = aux.openings_m[k], openings[k]
            mine = [p for p in pinches if p.frame == k]
            if now > g.open_above_m and mine:
                pinches = [p for p in pinches if p.frame != k]
            elif now <= g.closed_below_m < was and not mine:
                force = float(self._grip_force[k].Eval(context)[0]) if \
                    self._grip_force[k].HasValue(context) else 0.0
                pinch = close_gripper(self._model, cloth, X_WF[k], g.geometry,
                                      max(was, g.closed_below_m) if np.isfinite(was) else now,
                                      force, frame=k)
                if not pinch.empty:
                    pinches.append(pinch)
        pressed = aux.pressed
        if self._iron is not None:
            X_WI = self._frame_pose(query, self._iron.body_frame) @ self._iron.X_BI
            result = iron_press(self._model, cloth, X_WI, self._iron.X_WB,
                                self._iron_force_N(self._contacts.Eval(context)),
                                self._iron.soleplate)
            cloth, pressed = result.state, pressed | result.pressed
        result = step(self._model, cloth, self._params, self._scene.colliders, X_WS, self._dt,
                      X_WS_prev=aux.X_WS_prev, pinches=tuple(pinches),
                      X_WF=X_WF if len(X_WF) else None,
                      X_WF_prev=aux.X_WF_prev if len(X_WF) else None)
        new = result.state
        state.get_mutable_discrete_state(self._particles).set_value(
            np.concatenate([new.positions.ravel(), new.velocities.ravel()]))
        state.get_mutable_abstract_state(self._aux).set_value(replace(
            aux, rest_length=new.rest_length, rest_angle=new.rest_angle, pinches=result.pinches,
            openings_m=openings, X_WS_prev=X_WS, X_WF_prev=X_WF, step_count=new.step_count,
            pressed=pressed, slips=aux.slips + sum(result.slipped), self_pairs=new.self_pairs))

    # -- outputs -----------------------------------------------------------------------------
    def _positions(self, context) -> np.ndarray:
        n = self._model.n_particles
        return context.get_discrete_state(self._particles).get_value()[: 3 * n].reshape(n, 3)

    def _calc_positions(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._positions(context).ravel())

    def _calc_configuration(self, context, output) -> None:
        x = self._positions(context)
        config = output.get_mutable_value()
        for shell, gid in zip(self._shells, self._geometry_ids, strict=True):
            vertices = shell_vertices(x[shell.particles], shell.triangles,
                                      self._model.thickness[shell.particles])
            config.set_value(gid, vertices.ravel())

    def _attached(self, context) -> dict[str, np.ndarray]:
        aux = context.get_abstract_state(self._aux).get_value()
        out = {g.name: np.zeros(0, dtype=np.int64) for g in self._grippers}
        for p in aux.pinches:
            name = self._grippers[p.frame].name if p.frame < len(self._grippers) else str(p.frame)
            out[name] = np.concatenate([out.get(name, np.zeros(0, dtype=np.int64)), p.indices])
        return out

    def _calc_attached(self, context, output) -> None:
        output.set_value(self._attached(context))

    def _calc_ground_truth(self, context, output) -> None:
        aux = context.get_abstract_state(self._aux).get_value()
        quads = self._model.bending.quads
        field_ = np.zeros(self._model.n_particles)
        for j in range(quads.shape[1]):
            np.maximum.at(field_, quads[:, j], np.abs(aux.rest_angle))
        output.set_value(ClothGroundTruth(
            self._positions(context).copy(), self._model.mesh.garment_id,
            self._model.mesh.part, self._attached(context), field_, aux.slips))
