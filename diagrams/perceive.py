"""``laundry perceive METHOD INPUT``: a perception method on a user's own capture.

INPUT is a PCD or PLY point cloud (camera frame, metres; an organized PCD keeps its rows and
columns) or a 16-bit depth PNG in millimetres with ``--intrinsics fx,fy,cx,cy``. The camera
pose ``--camera-pose x,y,z,roll,pitch,yaw`` (m, degrees; default: 1.2 m above the origin
looking straight down) puts the capture in a world frame whose z is up. Writes
``DIR/result.json`` and pictures (ARCHITECTURE §10):

* ``wild`` → ``wrinkleness``, ``path_m`` (world waypoints), ``path_px`` ([row, col] in the
  input's grid; null for an unorganized cloud), or ``status``/``reason`` when there is
  nothing to iron; ``wild.png``, ``wrinkle_mask.png``, ``path.png``;
* ``grasp`` → ``grasps: [{position_m, rotation_matrix, score, method}]`` (world frame), or
  an empty list with ``status``/``reason``; ``entropy.png``, ``grasps.png``;
* ``unfold`` → ``status`` ("ok", "already unfolded", "no garment" or "failed") and
  ``reason``, ``pick_m``, ``place_m`` (world points), ``pick_px``, ``place_px`` ([row, col]
  in the input's grid; null for an unorganized cloud; the place point may lie beyond the
  image border), ``fold_edge_px`` and ``fold_edge_m`` (the fold edge's two endpoints), all
  null when there is nothing to do; ``stages`` (the §3 stage booleans),
  ``segmentation_method``, ``map`` (the same points in the height map's grid, the grid of
  the pictures) and ``planning_time_s``; ``segmentation.png``, ``clusters.png``,
  ``paths.png`` (the paper's Figs. 2–4 over the height map) and, for an image grid,
  ``unfold.png`` (the outline, fold edge and pick → place arrow over the input image).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import open3d as o3d
from pydrake.math import RigidTransform, RollPitchYaw

from systems.camera import CameraIntrinsics
from systems.grasp.cloud import depth_to_points, read_organized_pcd
from systems.grasp.entropy_method import select_grasps_entropy
from systems.grasp.mgac import select_grasps_mgac
from systems.grasp.types import METHODS as GRASP_METHODS
from systems.grasp.wrinkledness import select_grasps_wrinkledness
from systems.ironing.planner import plan_ironing
from systems.unfolding.image_points import to_image_px
from systems.unfolding.pictures import write_pictures
from systems.unfolding.planner import UnfoldPlan, plan_unfold

METHODS = ("wild", "grasp", "unfold", "collar")
DEFAULT_CAMERA_POSE = (0.0, 0.0, 1.2, 180.0, 0.0, 0.0)


@dataclass(frozen=True)
class Capture:
    """A capture as an (H, W, 3) grid of camera-frame points (NaN = no return; H = 1 for an
    unorganized cloud), its colours (or None) and the camera pose."""

    points_C: np.ndarray
    colors: np.ndarray | None
    X_WC: RigidTransform
    organized: bool
    intrinsics: CameraIntrinsics | None = None  # given (depth PNG) or fitted (organized)

    def points_W(self) -> np.ndarray:
        X = self.X_WC.GetAsMatrix4()
        return self.points_C.reshape(-1, 3) @ X[:3, :3].T + X[:3, 3]


def parse_floats(text: str, n: int, name: str) -> list[float]:
    """``n`` comma-separated numbers, or a ValueError naming the option."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"{name}: expected {n} comma-separated numbers, got '{text}'") from None
    if len(values) != n or not all(np.isfinite(values)):
        raise ValueError(f"{name}: expected {n} finite comma-separated numbers, got '{text}'")
    return values


def camera_pose(values: list[float]) -> RigidTransform:
    x, y, z, roll, pitch, yaw = values
    return RigidTransform(RollPitchYaw(np.radians([roll, pitch, yaw])), [x, y, z])


def load_capture(path: Path, X_WC: RigidTransform, intrinsics: list[float] | None) -> Capture:
    """Reads INPUT (see the module docstring); raises ValueError naming the file."""
    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".pcd":
        grid, rgb = read_organized_pcd(path)
        organized = grid.shape[0] > 1
        return Capture(grid, rgb, X_WC, organized,
                       fit_intrinsics(grid, path) if organized else None)
    if suffix == ".ply":
        cloud = o3d.io.read_point_cloud(str(path), remove_nan_points=False)
        points = np.asarray(cloud.points, dtype=np.float64)
        if len(points) == 0:
            raise ValueError(f"{path}: the cloud has no points")
        colors = (np.asarray(cloud.colors) * 255).astype(np.uint8) if cloud.has_colors() else None
        return Capture(points[None], None if colors is None else colors[None], X_WC, False)
    if suffix == ".png":
        if intrinsics is None:
            raise ValueError(f"{path}: a depth PNG needs --intrinsics fx,fy,cx,cy")
        depth_mm = cv2.imread(str(path), cv2.IMREAD_ANYDEPTH)
        if depth_mm is None or depth_mm.ndim != 2 or depth_mm.dtype != np.uint16:
            raise ValueError(f"{path}: expected a single-channel 16-bit depth PNG in mm")
        h, w = depth_mm.shape
        k = CameraIntrinsics(w, h, *intrinsics)
        depth = depth_mm.astype(np.float64) / 1000.0
        depth[depth_mm == 0] = np.nan
        return Capture(depth_to_points(depth, k), None, X_WC, organized=True, intrinsics=k)
    raise ValueError(f"{path}: unsupported input '{suffix}' (PCD, PLY or a 16-bit depth PNG)")


def fit_intrinsics(grid: np.ndarray, path: Path) -> CameraIntrinsics:
    """The pinhole intrinsics of an organized cloud: least squares of u = fx x/z + cx and
    v = fy y/z + cy over its valid points (the cloud's pixel grid is the camera's)."""
    h, w, _ = grid.shape
    v, u = np.mgrid[0:h, 0:w]
    z = grid[..., 2]
    ok = np.isfinite(grid).all(axis=2) & (z > 0)
    if ok.sum() < 10:
        raise ValueError(f"{path}: too few valid points to recover the camera intrinsics")
    fits = []
    zs = np.where(ok, z, 1.0)
    for coord, pix in ((grid[..., 0] / zs, u), (grid[..., 1] / zs, v)):
        A = np.column_stack([coord[ok], np.ones(ok.sum())])
        (f, c), *_ = np.linalg.lstsq(A, pix[ok].astype(float), rcond=None)
        fits.append((f, c))
    (fx, cx), (fy, cy) = fits
    if not (fx > 0 and fy > 0):
        raise ValueError(f"{path}: the organized cloud is not a pinhole camera's grid "
                         f"(fitted fx={fx:.1f}, fy={fy:.1f})")
    return CameraIntrinsics(w, h, float(fx), float(fy), float(cx), float(cy))


def _colormap(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    finite = np.isfinite(values)
    scaled = np.clip(np.nan_to_num((values - lo) / max(hi - lo, 1e-9)), 0, 1)
    picture = cv2.applyColorMap((255 * scaled).astype(np.uint8), cv2.COLORMAP_VIRIDIS)
    picture[~finite] = 0
    return picture


def perceive_wild(capture: Capture, out: Path) -> dict:
    """WiLD on the capture: the ironing plan as ``result.json`` fields, and its pictures."""
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(capture.points_W()))
    if capture.colors is not None:
        cloud.colors = o3d.utility.Vector3dVector(capture.colors.reshape(-1, 3) / 255.0)
    plan = plan_ironing(cloud)
    width = capture.points_C.shape[1]
    result = {"method": "wild", "wrinkleness": _finite_or_none(plan.wrinkleness),
              "path_m": np.asarray(plan.path_W).tolist(),
              "path_px": ([list(divmod(int(i), width)) for i in plan.path_input_index]
                          if capture.organized else None)}
    if plan.is_empty:
        result.update(status="empty", reason=plan.reason)
    else:
        result.update(status="ok", reason="")
    if plan.wild_image is not None and np.size(plan.wild_image):
        cv2.imwrite(str(out / "wild.png"), _colormap(np.asarray(plan.wild_image), -1.0, 1.0))
        mask = (np.asarray(plan.wrinkle_mask, dtype=bool) * 255).astype(np.uint8)
        cv2.imwrite(str(out / "wrinkle_mask.png"), mask)
        path = cv2.cvtColor(mask // 3, cv2.COLOR_GRAY2BGR)
        for r, c in np.asarray(plan.path_px, dtype=int).reshape(-1, 2):
            cv2.circle(path, (int(c), int(r)), 1, (0, 0, 255), -1)
        cv2.imwrite(str(out / "path.png"), path)
    return result


def perceive_grasp(capture: Capture, out: Path, method: str = "entropy") -> dict:
    """A grasp selector on the capture, in the world frame: ``entropy`` on the cloud,
    ``wrinkledness`` on its depth image, ``mgac`` on its colour and depth images."""
    if method not in GRASP_METHODS:
        raise ValueError(f"--method {method!r}: grasp methods are {', '.join(GRASP_METHODS)}")
    if method == "entropy":
        result = select_grasps_entropy(capture.points_C, X_WC=capture.X_WC)
    else:
        if capture.intrinsics is None:
            raise ValueError(f"--method {method}: needs an image grid (an organized PCD or a "
                             "depth PNG), not an unorganized cloud")
        depth = capture.points_C[..., 2]
        if method == "wrinkledness":
            result = select_grasps_wrinkledness(depth, capture.intrinsics, X_WC=capture.X_WC)
        else:
            if capture.colors is None:
                raise ValueError("--method mgac: needs colour (an organized PCD with rgb)")
            result = select_grasps_mgac(capture.colors, depth, capture.intrinsics,
                                        X_WC=capture.X_WC)
    record = {"method": "grasp", "grasp_method": method, **result.as_dict()}
    if result.maps is not None:
        score = np.asarray(result.maps.score, dtype=np.float64)
        picture = _colormap(score, float(np.nanmin(score)) if np.isfinite(score).any() else 0.0,
                            float(np.nanmax(score)) if np.isfinite(score).any() else 1.0)
        cv2.imwrite(str(out / ("entropy.png" if method == "entropy" else f"{method}.png")),
                    picture)
        for c in result.candidates:
            if c.pixel_rc is not None:
                r, col = (int(v) // result.maps.stride for v in c.pixel_rc)
                cv2.drawMarker(picture, (col, r), (0, 0, 255), cv2.MARKER_CROSS, 12, 2)
        cv2.imwrite(str(out / "grasps.png"), picture)
    return record


def _points_or_none(points) -> list | None:
    points = np.asarray(points, dtype=np.float64)
    return points.tolist() if points.size and np.isfinite(points).all() else None


def _image_px(capture: Capture, points_W) -> list | None:
    """[row, col] (nearest pixel) of world points in the capture's image grid, or None."""
    if capture.intrinsics is None or not np.isfinite(points_W).all():
        return None
    px = np.rint(to_image_px(points_W, capture.X_WC, capture.intrinsics))
    return px.astype(int).tolist() if np.isfinite(px).all() else None


def _unfold_overlay(capture: Capture, plan: UnfoldPlan) -> np.ndarray:
    """The input image (colour, else depth in grey) with the plan's outline (red), fold edge
    (cyan) and pick → place arrow (blue) projected onto it."""
    if capture.colors is not None:
        picture = np.ascontiguousarray(capture.colors[..., ::-1])
    else:
        z = capture.points_C[..., 2]
        finite = np.isfinite(z)
        lo, hi = (np.percentile(z[finite], [1, 99]) if finite.any() else (0.0, 1.0))
        grey = np.clip((hi - np.nan_to_num(z, nan=hi)) / max(hi - lo, 1e-9), 0, 1)
        picture = cv2.cvtColor((255 * grey).astype(np.uint8), cv2.COLOR_GRAY2BGR)

    def xy(points_W):
        rc = to_image_px(points_W, capture.X_WC, capture.intrinsics)
        return np.rint(rc[:, ::-1]).astype(np.int32) if np.isfinite(rc).all() else None

    if plan.frame is not None and len(plan.polygon_px):
        outline = xy(plan.frame.to_world(plan.polygon_px))
        if outline is not None:
            cv2.polylines(picture, [outline], True, (0, 0, 230), 2, cv2.LINE_AA)
    if plan.is_ok:
        edge = xy(plan.fold_edge_W)
        arrow = xy(np.array([plan.pick_W, plan.place_W]))
        if edge is not None:
            cv2.line(picture, tuple(edge[0]), tuple(edge[1]), (230, 230, 0), 3, cv2.LINE_AA)
        if arrow is not None:
            cv2.arrowedLine(picture, tuple(arrow[0]), tuple(arrow[1]), (255, 80, 0), 3,
                            cv2.LINE_AA, tipLength=0.1)
            cv2.circle(picture, tuple(arrow[0]), 5, (255, 80, 0), -1, cv2.LINE_AA)
    return picture


def perceive_unfold(capture: Capture, out: Path) -> dict:
    """The unfolding planner (Estévez et al. §3) on the capture: one pick and place action
    as ``result.json`` fields, and its pictures."""
    grid_W = capture.points_W().reshape(capture.points_C.shape)
    plan = plan_unfold(grid_W, colors=capture.colors)
    ok = plan.is_ok
    pixels = (_image_px(capture, np.array([plan.pick_W, plan.place_W, *plan.fold_edge_W]))
              if ok and capture.organized else None)
    result = {
        "method": "unfold", "status": plan.status, "reason": plan.reason,
        "pick_m": _points_or_none(plan.pick_W), "place_m": _points_or_none(plan.place_W),
        "pick_px": pixels[0] if pixels else None,
        "place_px": pixels[1] if pixels else None,
        "fold_edge_px": pixels[2:] if pixels else None,
        "fold_edge_m": _points_or_none(plan.fold_edge_W) if ok else None,
        "stages": plan.stages, "segmentation_method": plan.method,
        "map": {"cell_m": plan.frame.cell_m if plan.frame is not None else None,
                "pick_px": _points_or_none(plan.pick_px),
                "place_px": _points_or_none(plan.place_px),
                "fold_edge_px": _points_or_none(plan.fold_edge_px) if ok else None},
        "planning_time_s": plan.info.get("time_total_s"),
    }
    write_pictures(plan, out)
    if capture.organized and capture.intrinsics is not None:
        cv2.imwrite(str(out / "unfold.png"), _unfold_overlay(capture, plan))
    return result


def _finite_or_none(value) -> float | None:
    value = float(value)
    return value if np.isfinite(value) else None


def perceive(method: str, input_path: Path, out: Path, *, camera_pose_text: str | None = None,
             intrinsics_text: str | None = None, grasp_method: str | None = None,
             model_path: Path | None = None, depth_path: Path | None = None,
             color_to_depth_text: str | None = None) -> dict:
    """Runs ``method`` on ``input_path`` (for ``collar``: the colour image, with
    ``depth_path`` and ``model_path``) and writes ``out/result.json``; returns the record."""
    if method not in METHODS:
        raise ValueError(f"unknown method '{method}' (known: {', '.join(METHODS)})")
    if method == "collar":
        from diagrams.perceive_collar import perceive_collar

        if depth_path is None:
            raise ValueError("perceive collar needs the depth image after the colour image")
        return perceive_collar(model_path, input_path, depth_path, out,
                               intrinsics_text=intrinsics_text,
                               camera_pose_text=camera_pose_text,
                               color_to_depth_text=color_to_depth_text)
    if model_path is not None or depth_path is not None or color_to_depth_text is not None:
        raise ValueError(f"a depth image, --model and --color-to-depth are for 'perceive "
                         f"collar', not '{method}'")
    if grasp_method is not None and method != "grasp":
        raise ValueError(f"--method: only 'perceive grasp' takes a method, not '{method}'")
    pose = camera_pose(parse_floats(camera_pose_text, 6, "--camera-pose")
                       if camera_pose_text else list(DEFAULT_CAMERA_POSE))
    intrinsics = parse_floats(intrinsics_text, 4, "--intrinsics") if intrinsics_text else None
    capture = load_capture(Path(input_path), pose, intrinsics)
    out.mkdir(parents=True, exist_ok=True)
    if method == "wild":
        record = perceive_wild(capture, out)
    elif method == "unfold":
        record = perceive_unfold(capture, out)
    else:
        record = perceive_grasp(capture, out, grasp_method or "entropy")
    record["input"] = str(input_path)
    (out / "result.json").write_text(json.dumps(record, indent=2) + "\n")
    return record
