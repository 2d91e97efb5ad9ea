"""``laundry perceive collar --model MODEL RGB DEPTH --intrinsics fx,fy,cx,cy``: the collar
detector (Ramisa et al. 2012, :mod:`systems.collar`) on a user's colour and depth images.

Inputs: RGB, an 8-bit colour image (PNG, JPEG, ...); DEPTH, a 16-bit depth PNG in
millimetres (0 = no return; a Kinect's) or a ``.npy`` of float metres; ``--intrinsics`` the
depth camera's pinhole fx, fy, cx, cy [px]. The detector works on the depth image's pixel
grid. A colour image of another size is mapped onto it by ``--color-to-depth`` "s,tx,ty" or
"sx,sy,tx,ty": the colour pixel (col, row) lands on the depth pixel
(sx·col + tx, sy·row + ty); without it, a colour image of the depth's size is taken as
registered, and one of another size is scaled to the depth's size (the assumption that both
cameras see the same field of view, recorded in ``result.json``). ``--camera-pose
x,y,z,roll,pitch,yaw`` (m, degrees; default 1.2 m above the origin looking straight down)
puts the grasps in a z-up world. Models trained with ``--cloth-mask`` need the cloth mask
the paper assumes: ``--mask`` (a PNG on the depth grid, non-zero = cloth), or without it the
cloth is segmented from the table (``systems.collar.cloth_mask``: the table plane seen from
``--camera-pose``, and a colour threshold); an image with no cloth found gives
``no_collar``, with the segmentation's reason in ``notes``.

Writes ``DIR/result.json``: ``method`` "collar", ``status`` and ``reason`` (``no_collar``
when nothing is found), ``grasps`` (ARCHITECTURE §10: ``position_m``, ``rotation_matrix``,
``score``, ``method``, plus ``box_px`` and ``grasp_px``), the best detection's ``box_px``,
``score`` and ``grasp_px`` at the top level (null when none), ``detections`` (every detection
as ``Detection.as_dict``), the ``color_to_depth`` mapping used, the model's feature set and
``timings_s``; pictures ``probability.png`` (the first layer's probability map, Fig. 3) and
``detections.png`` (the colour image on the depth grid, the windows best = red, their grasp
points as crosses). Pixel coordinates are [row, col] on the depth grid.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray
from pydrake.math import RigidTransform, RollPitchYaw

from systems.camera import CameraIntrinsics
from systems.collar import CollarDetector
from systems.grasp.collar_method import detection_candidates
from systems.grasp.types import STATUS_NO_COLLAR

DEFAULT_CAMERA_POSE = (0.0, 0.0, 1.2, 180.0, 0.0, 0.0)  # as `laundry perceive`'s


def _floats(text: str, counts: tuple[int, ...], name: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"{name}: expected comma-separated numbers, got '{text}'") from None
    if len(values) not in counts or not all(np.isfinite(values)):
        want = " or ".join(str(c) for c in counts)
        raise ValueError(f"{name}: expected {want} finite comma-separated numbers, got "
                         f"'{text}'")
    return values


def read_depth(path: Path) -> NDArray[np.float64]:
    """Depth [m] (NaN = no return) from a 16-bit PNG in mm or a ``.npy`` in metres."""
    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    if path.suffix.lower() == ".npy":
        depth = np.load(path, allow_pickle=False)
        if depth.ndim != 2 or not np.issubdtype(depth.dtype, np.floating):
            raise ValueError(f"{path}: expected a 2-D float array of metres")
        depth = depth.astype(np.float64)
    else:
        mm = cv2.imread(str(path), cv2.IMREAD_ANYDEPTH)
        if mm is None or mm.ndim != 2 or mm.dtype != np.uint16:
            raise ValueError(f"{path}: expected a single-channel 16-bit depth PNG in mm")
        depth = mm.astype(np.float64) / 1000.0
    return np.where(np.isfinite(depth) & (depth > 0), depth, np.nan)


def read_rgb(path: Path) -> NDArray[np.uint8]:
    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"{path}: not a colour image")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def color_on_depth_grid(rgb: NDArray[np.uint8], depth_hw: tuple[int, int],
                        mapping: list[float] | None) -> tuple[NDArray[np.uint8], dict]:
    """The colour image resampled onto the depth grid, and the mapping used
    (``{"sx", "sy", "tx", "ty", "assumed"}``: depth (col, row) = (sx·col + tx, sy·row + ty))."""
    H, W = depth_hw
    h, w = rgb.shape[:2]
    if mapping is None:
        sx, sy, tx, ty = W / w, H / h, 0.0, 0.0
        assumed = ("registered (same size)" if (h, w) == (H, W) else
                   "scaled to the depth image's size: the same field of view assumed")
    else:
        sx, sy, tx, ty = mapping if len(mapping) == 4 else (mapping[0], *mapping)
        assumed = "given (--color-to-depth)"
        if not (sx > 0 and sy > 0):
            raise ValueError(f"--color-to-depth: scales must be positive, got {sx}, {sy}")
    M = np.float32([[sx, 0.0, tx], [0.0, sy, ty]])
    shrink = sx < 1.0 or sy < 1.0
    out = cv2.warpAffine(rgb, M, (W, H), flags=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0))
    return out, {"sx": float(sx), "sy": float(sy), "tx": float(tx), "ty": float(ty),
                 "assumed": assumed}


def _probability_picture(pmap: NDArray) -> NDArray[np.uint8]:
    finite = np.isfinite(pmap)
    scaled = np.clip(np.nan_to_num(pmap, nan=0.0), 0.0, 1.0)
    picture = cv2.applyColorMap((255 * scaled).astype(np.uint8), cv2.COLORMAP_VIRIDIS)
    picture[~finite] = 0
    return picture


def _detections_picture(rgb: NDArray[np.uint8], detections) -> NDArray[np.uint8]:
    picture = np.ascontiguousarray(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    for k in range(len(detections) - 1, -1, -1):
        d = detections[k]
        r0, r1, c0, c1 = d.box
        colour = (0, 0, 255) if k == 0 else (0, 220, 255)
        cv2.rectangle(picture, (c0, r0), (c1 - 1, r1 - 1), colour, 2 if k == 0 else 1)
        r, c = d.grasp_px
        cv2.drawMarker(picture, (c, r), colour, cv2.MARKER_CROSS, 12, 2)
        cv2.putText(picture, str(k + 1), (c0 + 3, r0 + 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    colour, 1, cv2.LINE_AA)
    return picture


def perceive_collar(model_path: Path, rgb_path: Path, depth_path: Path, out: Path, *,
                    intrinsics_text: str | None, camera_pose_text: str | None = None,
                    color_to_depth_text: str | None = None, mask_path: Path | None = None,
                    refine: bool | None = None) -> dict:
    """Runs the collar detector on one colour + depth pair and writes ``out/result.json``
    and the pictures (module docstring); returns the record.

    Raises:
        ValueError: a missing or malformed input or model (the message names it).
    """
    if model_path is None:
        raise ValueError("perceive collar needs --model MODEL (from `laundry train collars`)")
    if intrinsics_text is None:
        raise ValueError("perceive collar needs --intrinsics fx,fy,cx,cy (the depth camera's)")
    detector = CollarDetector.load(Path(model_path))  # CollarModelError names the file
    depth = read_depth(Path(depth_path))
    H, W = depth.shape
    fx, fy, cx, cy = _floats(intrinsics_text, (4,), "--intrinsics")
    K = CameraIntrinsics(W, H, fx, fy, cx, cy)
    pose = _floats(camera_pose_text, (6,), "--camera-pose") if camera_pose_text else \
        list(DEFAULT_CAMERA_POSE)
    X_WC = RigidTransform(RollPitchYaw(np.radians(pose[3:])), pose[:3])
    mapping = _floats(color_to_depth_text, (3, 4), "--color-to-depth") \
        if color_to_depth_text else None
    rgb, used = color_on_depth_grid(read_rgb(Path(rgb_path)), (H, W), mapping)
    mask, segmentation_note = None, ""
    if mask_path is not None:
        m = cv2.imread(str(mask_path), cv2.IMREAD_GRAYSCALE)
        if m is None or m.shape != (H, W):
            raise ValueError(f"{mask_path}: expected a {W}×{H} grey mask on the depth grid")
        mask = m > 0
    else:
        from systems.collar.cloth_mask import mask_the_model_needs

        cloth = mask_the_model_needs(detector.model.info, rgb, depth, K, X_WC)
        if cloth is not None:  # an empty mask gives no detection
            mask, segmentation_note = cloth.mask, cloth.reason
    result = detector.detect_with_maps(rgb, depth, mask=mask, intrinsics=K, X_WC=X_WC,
                                       refine=refine)
    pairs = detection_candidates(result.detections, X_WC)
    grasps = [{**c.as_dict(), "box_px": list(d.box), "grasp_px": list(d.grasp_px),
               "probability": d.probability} for d, c in pairs]
    best = result.detections[0] if result.detections else None
    notes = [f"cloth segmentation: {segmentation_note}"] if segmentation_note else []
    focal = detector.model.params.features.focal_px
    if abs(focal - fx) > 0.05 * fx:
        notes.append(f"the model was trained for f = {focal:g} px, this camera has fx = "
                     f"{fx:g} px: the depth features' scale differs")
    if not result.detections:
        status, reason = STATUS_NO_COLLAR, "no collar: the detector scored no window"
    elif not grasps:
        status, reason = STATUS_NO_COLLAR, "no collar with depth at its grasp point"
    else:
        status, reason = "ok", ""
    record = {
        "method": "collar", "status": status, "reason": reason, "grasps": grasps,
        "box_px": list(best.box) if best else None, "score": best.score if best else None,
        "grasp_px": list(best.grasp_px) if best else None,
        "detections": [d.as_dict() for d in result.detections],
        "feature_set": detector.model.feature_set, "color_to_depth": used,
        "image_hw": [H, W], "notes": notes,
        "timings_s": {k: round(v, 4) for k, v in result.timings_s.items()},
        "model": str(model_path), "input": {"rgb": str(rgb_path), "depth": str(depth_path)},
    }
    out.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out / "probability.png"), _probability_picture(result.probability_map_px()))
    cv2.imwrite(str(out / "detections.png"), _detections_picture(rgb, result.detections))
    (out / "result.json").write_text(json.dumps(record, indent=2) + "\n")
    return record


def main(argv: list[str] | None = None) -> int:
    """``python -m diagrams.perceive_collar --model M RGB DEPTH --intrinsics ...`` (the same
    as ``laundry perceive collar`` once the CLI dispatches to it)."""
    import argparse
    import sys

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rgb", type=Path)
    parser.add_argument("depth", type=Path)
    parser.add_argument("--model", type=Path, required=True)
    parser.add_argument("--intrinsics", required=True)
    parser.add_argument("--camera-pose", default=None)
    parser.add_argument("--color-to-depth", default=None)
    parser.add_argument("--mask", type=Path, default=None)
    parser.add_argument("--out", type=Path, default=Path("out") / "perceive" / "collar")
    args = parser.parse_args(argv)
    try:
        record = perceive_collar(args.model, args.rgb, args.depth, args.out,
                                 intrinsics_text=args.intrinsics,
                                 camera_pose_text=args.camera_pose,
                                 color_to_depth_text=args.color_to_depth, mask_path=args.mask)
    except ValueError as e:
        print(f"laundry: {e}", file=sys.stderr)
        return 2
    print(json.dumps({k: record[k] for k in ("status", "reason", "box_px", "score",
                                             "grasp_px")}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
