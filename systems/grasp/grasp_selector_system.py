"""``GraspSelector``: the Drake system around the grasp-selection methods of this package."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import Context, LeafSystem, ValueProducer
from pydrake.systems.sensors import (
    CameraInfo,
    ImageDepth32F,
    ImageGrey8U,
    ImageLabel16I,
    ImageRgba8U,
)

from systems.grasp.cloud import CameraIntrinsics, depth_to_points
from systems.grasp.collar_method import select_grasps_collar
from systems.grasp.entropy_method import EntropyGraspParams, select_grasps_entropy
from systems.grasp.mgac import MgacParams, select_grasps_mgac
from systems.grasp.types import (
    COLLAR_METHOD,
    STATUS_EMPTY_INPUT,
    GraspMaps,
    GraspResult,
    first_grasps,
    parse_method_chain,
)
from systems.grasp.wrinkledness import WrinklednessParams, select_grasps_wrinkledness

Params = EntropyGraspParams | MgacParams | WrinklednessParams
# Each image method's parameter type; its default instance holds the paper's values.
_PARAM_TYPES: dict[str, type[Params]] = {
    "entropy": EntropyGraspParams, "mgac": MgacParams, "wrinkledness": WrinklednessParams,
}


class GraspSelector(LeafSystem):
    """Ranks grasp poses on a camera's images with one of the grasp-selection methods, or
    with a fallback chain of them ("entropy+mgac").

    .. pydrake_system::

        name: GraspSelector
        input_ports:
        - rgb_image
        - depth_image
        - X_WC
        output_ports:
        - grasp_candidates
        - entropy_map
        - convexity_map
        - mask
        - labels

    Inputs: ``rgb_image`` (``ImageRgba8U``; only read by ``mgac`` and ``collar``), ``depth_image``
    (``ImageDepth32F``, metres; NaN, 0 and +inf are "no return"), ``X_WC`` (``RigidTransform``,
    the camera's pose in the world; if left unconnected, the ``X_WC`` given at construction).
    The intrinsics are given at construction.

    Outputs: ``grasp_candidates`` (``GraspResult``: the ranked ``GraspCandidate``\\ s in the
    world frame, or the empty result with its reason — an empty bin is not an error);
    ``entropy_map`` (``ImageDepth32F``: the method's score map — normalised weighted entropy,
    wrinkledness / log n, MGAC's SW-filter image in [0, 1], or the collar detector's
    probability map; NaN where not computed);
    ``convexity_map`` (``ImageGrey8U``, 255 = convex point; entropy method only);
    ``mask`` (``ImageGrey8U``, 255 = high-entropy area / garment clusters / cloth / collar
    windows); ``labels`` (``ImageLabel16I``: wrinkle, cluster or collar-window id, 0 =
    none). All images have the camera's size.

    Everything is computed once per input change, lazily, in one cache entry whose
    prerequisites are only the input ports the method reads; every output reads that entry.
    The system has no state.
    """

    def __init__(
        self,
        camera_info: CameraInfo | CameraIntrinsics,
        method: str = "entropy",
        params: Params | None = None,
        *,
        X_WC: RigidTransform | None = None,
        roi: tuple[int, int, int, int] | None = None,
        collar_model_path: str | Path | None = None,
    ) -> None:
        """
        Args:
            camera_info: the depth (and registered colour) camera's intrinsics.
            method: "entropy" (point-cloud paper), "mgac" (washer-loading paper),
                "wrinkledness" (Ramisa 2012 §II-D) or "collar" (Ramisa 2012 whole: the
                collar detector, ``systems.grasp.collar_method``); or a fallback chain of
                the first three joined by "+", e.g. "entropy+mgac": each next method runs
                only when the one before saw cloth but found no grasp on it
                (:func:`systems.grasp.types.first_grasps`).
            params: the method's parameter dataclass (default: the paper's values; for
                "collar" a ``systems.collar.DetectionParams`` replacing the model's own);
                for a chain, a mapping from method name to its parameters (the methods
                left out keep their defaults).
            X_WC: the camera pose used while the ``X_WC`` port is unconnected.
            roi: MGAC's basket region ``(row0, row1, col0, col1)`` in the image.
            collar_model_path: "collar" only: the detector's model file (``laundry train
                collars``), trained for this camera's focal length.

        Raises:
            ValueError: unknown method, parameters of another method, bad intrinsics or ROI;
                for "collar", no model path, a missing or unusable model file (named), or a
                model trained for another focal length.
        """
        super().__init__()
        chain = parse_method_chain(method)
        self._intrinsics = (
            camera_info if isinstance(camera_info, CameraIntrinsics)
            else CameraIntrinsics.from_camera_info(camera_info)
        )
        if collar_model_path is not None and method != COLLAR_METHOD:
            raise ValueError(f"collar_model_path is for method 'collar', not {method!r}")
        self._detector = None
        if method == COLLAR_METHOD:
            self._detector = _collar_detector(collar_model_path, params, self._intrinsics)
            params = self._detector.model.params.detection
        self._chain_params = _chain_params(chain, params) if method != COLLAR_METHOD \
            else {COLLAR_METHOD: params}
        if roi is not None:
            r0, r1, c0, c1 = roi
            k = self._intrinsics
            if not (0 <= r0 < r1 <= k.height and 0 <= c0 < c1 <= k.width):
                raise ValueError(f"roi {roi!r} must lie inside the {k.height}×{k.width} image")
        if X_WC is not None and not isinstance(X_WC, RigidTransform):
            raise ValueError(f"X_WC must be a RigidTransform, got {type(X_WC).__name__}")
        self._method = method
        self._chain = chain
        self._default_X_WC = X_WC
        self._roi = roi
        w, h = self._intrinsics.width, self._intrinsics.height
        self._rgb = self.DeclareAbstractInputPort(
            "rgb_image", AbstractValue.Make(ImageRgba8U(w, h))
        )
        self._depth = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F(w, h))
        )
        self._pose = self.DeclareAbstractInputPort("X_WC", AbstractValue.Make(RigidTransform()))
        reads = [self._depth, self._pose] + (
            [self._rgb] if {"mgac", COLLAR_METHOD} & set(chain) else [])
        empty = GraspResult.empty(chain[0], STATUS_EMPTY_INPUT, "not computed")
        self._cache = self.DeclareCacheEntry(
            description="grasp selection",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(empty).Clone, calc=self._calc_result
            ),
            prerequisites_of_calc={self.input_port_ticket(p.get_index()) for p in reads},
        )
        ticket = {self._cache.ticket()}
        self.DeclareAbstractOutputPort(
            "grasp_candidates", lambda: AbstractValue.Make(empty), self._calc_candidates,
            prerequisites_of_calc=ticket,
        )
        for name, image_type, calc in (
            ("entropy_map", ImageDepth32F, self._calc_score),
            ("convexity_map", ImageGrey8U, self._calc_convexity),
            ("mask", ImageGrey8U, self._calc_mask),
            ("labels", ImageLabel16I, self._calc_labels),
        ):
            self.DeclareAbstractOutputPort(
                name, lambda t=image_type: AbstractValue.Make(t(w, h)), calc,
                prerequisites_of_calc=ticket,
            )

    @property
    def method(self) -> str:
        """The method as given: one name, or a chain such as "entropy+mgac"."""
        return self._method

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self._intrinsics

    # -- the one computation -----------------------------------------------------------------

    def _X_WC(self, context: Context) -> RigidTransform:
        if self._pose.HasValue(context):
            return self._pose.Eval(context)
        if self._default_X_WC is None:
            raise ValueError(
                "GraspSelector: the X_WC input port is not connected and no X_WC was given "
                "at construction"
            )
        return self._default_X_WC

    def _calc_result(self, context: Context, value: AbstractValue) -> None:
        value.set_value(first_grasps(self._chain, lambda m: self._select(m, context)))

    def _select(self, method: str, context: Context) -> GraspResult:
        """One method's result on the current images."""
        k = self._intrinsics
        depth = self._depth.Eval(context).data[:, :, 0]
        X_WC = self._X_WC(context)
        params = self._chain_params[method]
        if method == "entropy":
            return select_grasps_entropy(depth_to_points(depth, k), X_WC=X_WC, params=params)
        if method == "mgac":
            rgb = self._rgb.Eval(context).data[:, :, :3]
            return select_grasps_mgac(rgb, depth, k, X_WC=X_WC, roi=self._roi, params=params)
        if method == COLLAR_METHOD:
            rgb = self._rgb.Eval(context).data[:, :, :3]
            return select_grasps_collar(self._detector, rgb, depth, k, X_WC=X_WC)
        return select_grasps_wrinkledness(depth, k, X_WC=X_WC, params=params)

    def _maps(self, context: Context) -> GraspMaps | None:
        result: GraspResult = self._cache.Eval(context)
        if result.maps is None:
            return None
        return result.maps.upsampled((self._intrinsics.height, self._intrinsics.width))

    # -- outputs -----------------------------------------------------------------------------

    def _calc_candidates(self, context: Context, value: AbstractValue) -> None:
        value.set_value(self._cache.Eval(context))

    def _calc_score(self, context: Context, value: AbstractValue) -> None:
        maps = self._maps(context)
        image = value.get_mutable_value()
        image.mutable_data[:, :, 0] = np.nan if maps is None else maps.score

    def _calc_convexity(self, context: Context, value: AbstractValue) -> None:
        maps = self._maps(context)
        value.get_mutable_value().mutable_data[:, :, 0] = (
            0 if maps is None else np.where(maps.convexity, 255, 0)
        )

    def _calc_mask(self, context: Context, value: AbstractValue) -> None:
        maps = self._maps(context)
        value.get_mutable_value().mutable_data[:, :, 0] = (
            0 if maps is None else np.where(maps.mask, 255, 0)
        )

    def _calc_labels(self, context: Context, value: AbstractValue) -> None:
        maps = self._maps(context)
        value.get_mutable_value().mutable_data[:, :, 0] = 0 if maps is None else maps.labels


def _chain_params(chain: tuple[str, ...], params: object | None) -> dict[str, Params]:
    """Each chained method's parameters: ``params`` itself for one method, a mapping by name
    for a chain; the defaults for the methods not given.

    Raises:
        ValueError: parameters of another method, or a mapping naming methods not in the chain.
    """
    if len(chain) == 1:
        given = {} if params is None else {chain[0]: params}
    elif params is None:
        given = {}
    elif isinstance(params, Mapping):
        given = dict(params)
        if set(given) - set(chain):
            raise ValueError(f"params name methods {sorted(set(given) - set(chain))} that "
                             f"are not in the chain {'+'.join(chain)!r}")
    else:
        raise ValueError(f"params for the chain {'+'.join(chain)!r} must be a mapping from "
                         f"method name to parameters, got {type(params).__name__}")
    out: dict[str, Params] = {}
    for m in chain:
        p = given.get(m)
        p = _PARAM_TYPES[m]() if p is None else p
        if not isinstance(p, _PARAM_TYPES[m]):
            raise ValueError(f"params for method {m!r} must be {_PARAM_TYPES[m].__name__}, "
                             f"got {type(p).__name__}")
        out[m] = p
    return out


def _collar_detector(path: str | Path | None, params: object | None,
                     intrinsics: CameraIntrinsics):
    """The collar detector of ``method="collar"``, loaded from ``path`` (systems.collar is
    imported here: it builds on this package's wrinkledness layer)."""
    from systems.collar import CollarDetector, CollarModelError, DetectionParams

    if path is None:
        raise ValueError("GraspSelector(method='collar') needs collar_model_path: a model file "
                         "written by `laundry train collars`")
    try:
        detector = CollarDetector.load(Path(path))
    except CollarModelError as err:
        raise ValueError(f"GraspSelector(method='collar'): collar_model_path {err}") from None
    model = detector.model
    if params is not None:
        if not isinstance(params, DetectionParams):
            raise ValueError("params for method 'collar' must be DetectionParams, got "
                             f"{type(params).__name__}")
        model = replace(model, params=replace(model.params, detection=params))
        detector = CollarDetector(model)
    focal = model.params.features.focal_px
    if abs(focal - intrinsics.fx) > 0.05 * intrinsics.fx:
        raise ValueError(f"GraspSelector(method='collar'): {path}: the model was trained for "
                         f"a focal length of {focal:g} px, the camera has fx = "
                         f"{intrinsics.fx:g} px (retrain it on this camera's images)")
    return detector
