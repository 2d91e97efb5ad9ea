"""Draws the cloth in Meshcat, live and in HTML replays.

Drake's ``MeshcatVisualizer`` skips deformable geometry, and Meshcat recordings animate
transforms and properties, not vertex updates. So the cloth draws itself: live, one triangle
mesh per garment is replaced every publish; when recording, every ``replay_period_s`` a new
mesh is added under ``/cloth/frames/k`` and the recording switches its ``visible`` property
on at its time and off when the next frame appears, so the replay animates the cloth.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat, Rgba
from pydrake.systems.framework import LeafSystem

from systems.cloth.model import ClothModel
from systems.cloth.render_shell import GarmentShell


class ClothMeshcatVisualizer(LeafSystem):
    """Publishes the cloth's triangle meshes to Meshcat.

    .. pydrake_system::

        name: ClothMeshcatVisualizer
        input_ports:
        - positions
    """

    def __init__(self, meshcat: Meshcat, model: ClothModel, shells: tuple[GarmentShell, ...],
                 *, record: bool, publish_period_s: float = 1 / 30, replay_period_s: float = 0.1,
                 prefix: str = "/cloth"):
        super().__init__()
        self._meshcat, self._model, self._shells = meshcat, model, shells
        self._record, self._prefix = record, prefix
        self._positions = self.DeclareVectorInputPort("positions", 3 * model.n_particles)
        period = replay_period_s if record else publish_period_s
        self.DeclarePeriodicPublishEvent(period, 0.0, self._draw)
        self.DeclareForcedPublishEvent(self._draw)
        self._frame = 0

    def _draw(self, context) -> None:
        x = self._positions.Eval(context).reshape(-1, 3)
        t = float(context.get_time())
        if self._record:
            path = f"{self._prefix}/frames/{self._frame:05d}"
            self._set_meshes(path, x)
            self._meshcat.SetProperty(path, "visible", False, 0.0)
            self._meshcat.SetProperty(path, "visible", True, t)
            if self._frame > 0:
                previous = f"{self._prefix}/frames/{self._frame - 1:05d}"
                self._meshcat.SetProperty(previous, "visible", False, t)
            self._frame += 1
        else:
            self._set_meshes(f"{self._prefix}/live", x)

    def _set_meshes(self, path: str, x: np.ndarray) -> None:
        for k, shell in enumerate(self._shells):
            garment = self._model.garments[k]
            vertices = np.asfortranarray(x[shell.particles].T)
            faces = np.asfortranarray(shell.triangles.T.astype(np.int32))
            self._meshcat.SetTriangleMesh(f"{path}/{k}_{garment.name}", vertices, faces,
                                          Rgba(*garment.rgba))
