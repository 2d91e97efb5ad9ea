"""Several depth frames into one: the simplest stand-in for the paper's reconstruction.

Estévez et al. §3.1 plan on "a high-resolution 3D reconstruction [...] that combines
different depth views of the garment" (Kinect Fusion), not on one frame. On one simulated
Xtion frame at 1.2 m the table's depth noise is σ ≈ 2.6 mm (axial noise and a 4.2 mm
disparity step), so the layer threshold (``UnfoldParams.layer_threshold``: 2.5 σ ≈ 6.5 mm)
hides the ≈ 4 mm step of a thin garment's fold. A static camera over a still garment sees
the same surface in every frame with independent noise (``stations.depth_noise`` draws each
frame's noise from its own time), so the per-pixel mean of N frames has σ/√N: 10 frames give
≈ 0.8 mm. :func:`average_depth` is that mean; :class:`DepthAverager` keeps the last frames
while the scene is still.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem, State
from pydrake.systems.sensors import ImageDepth32F


def average_depth(frames: Sequence[np.ndarray], min_valid_fraction: float = 0.5
                  ) -> np.ndarray:
    """The NaN-aware per-pixel mean of depth frames (H, W) [m] (float32): a pixel's mean
    over the frames where it has a return (finite, > 0); NaN where fewer than
    ``min_valid_fraction`` of the frames have one (the flickering returns at edges and
    grazing angles, whose mean would mix surfaces). The mean, not the median: the depth is
    quantized more coarsely than its noise is wide, and the mean of dithered levels
    resolves steps finer than a level, the median does not.

    Raises:
        ValueError: no frame, frames of different shapes, or a fraction outside (0, 1].
    """
    if not 0 < min_valid_fraction <= 1:
        raise ValueError(f"min_valid_fraction must be in (0, 1], got {min_valid_fraction!r}")
    if len(frames) == 0:
        raise ValueError("average_depth: no frame")
    stack = np.stack([np.asarray(f, dtype=np.float64) for f in frames])  # raises on shapes
    if stack.ndim != 3:
        raise ValueError(f"average_depth: frames must be 2-D, got shape {stack.shape[1:]}")
    valid = np.isfinite(stack) & (stack > 0)
    count = valid.sum(axis=0)
    total = np.where(valid, stack, 0.0).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = total / count
    mean[count < min_valid_fraction * len(frames)] = np.nan
    return mean.astype(np.float32)


class DepthAverager(LeafSystem):
    """Averages the last ``num_frames`` depth frames sampled while the scene is still.

    .. pydrake_system::

        name: DepthAverager
        input_ports:
        - depth_image
        - still
        output_ports:
        - depth_image

    ``depth_image`` (``ImageDepth32F``, metres, NaN / 0 / ±inf = no return) in and out;
    ``still`` (abstract, any value) tells whether the scene holds still: a frame is sampled
    every ``period_s`` (the camera's frame period; ``offset_s`` into it, so that each sample
    is a new camera frame) while ``is_still(still)`` is true, and the frames are dropped when
    it turns false (the garment is being moved). Without a connected ``still`` the scene is
    always still. The output is :func:`average_depth` of the kept frames, or the current
    input frame while none is kept. State: the kept frames (abstract).
    """

    def __init__(self, width: int, height: int, num_frames: int, period_s: float,
                 offset_s: float = 0.0, is_still: Callable[[object], bool] | None = None,
                 still_model: object = None, min_valid_fraction: float = 0.5) -> None:
        super().__init__()
        if int(num_frames) < 1:
            raise ValueError(f"DepthAverager: num_frames must be >= 1, got {num_frames}")
        if not period_s > 0 or not 0 <= offset_s < period_s:
            raise ValueError(f"DepthAverager: need period_s > 0 and 0 <= offset_s < period_s, "
                             f"got {period_s}, {offset_s}")
        self._n = int(num_frames)
        self._is_still = is_still if is_still is not None else (lambda _: True)
        self._min_valid = float(min_valid_fraction)
        average_depth([np.ones((1, 1))], self._min_valid)  # checks the fraction
        self._depth = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F(width, height)))
        self._still = self.DeclareAbstractInputPort("still", AbstractValue.Make(still_model))
        self._frames = self.DeclareAbstractState(AbstractValue.Make(()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, offset_s, self._sample)
        self.DeclareAbstractOutputPort(
            "depth_image", lambda: AbstractValue.Make(ImageDepth32F(width, height)),
            self._calc_depth,
            prerequisites_of_calc={self.all_state_ticket(), self._depth.ticket()})

    @property
    def num_frames(self) -> int:
        return self._n

    def frames(self, context: Context) -> tuple[np.ndarray, ...]:
        """The frames kept in ``context`` (oldest first)."""
        return context.get_abstract_state(int(self._frames)).get_value()

    def _sample(self, context: Context, state: State) -> None:
        still = (not self._still.HasValue(context)) or bool(
            self._is_still(self._still.Eval(context)))
        kept = self.frames(context)
        if still:
            frame = self._depth.Eval(context).data[:, :, 0].copy()
            kept = (*kept, frame)[-self._n:]
        else:
            kept = ()
        state.get_mutable_abstract_state(int(self._frames)).set_value(kept)

    def _calc_depth(self, context: Context, output: AbstractValue) -> None:
        kept = self.frames(context)
        image = output.get_mutable_value()
        if kept:
            image.mutable_data[:, :, 0] = average_depth(kept, self._min_valid)
        else:
            image.mutable_data[:, :, 0] = self._depth.Eval(context).data[:, :, 0]
