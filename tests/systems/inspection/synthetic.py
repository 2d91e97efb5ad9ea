"""Constructed images with known answers for the inspection tests.

A washer with the bundled model's geometry stands at the world origin (washer frame = W):
tag36h11 id 0 (black square 0.1 m) centred at (0.15, 0, 0.851) on the top panel, the door
opening (r 0.15 m) and its gasket (r 0.15 .. 0.185 m) centred at (0.30, 0, 0.45) on the front
face x = 0.30. Each plane is drawn face-on as a texture and warped into a pinhole camera by
the homography of four of its points, projected independently of the code under test.
"""

from __future__ import annotations

import cv2
import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from systems.camera import CameraIntrinsics

K = CameraIntrinsics(640, 480, 700.0, 700.0, 319.5, 239.5)
P_WT = np.array([0.15, 0.0, 0.851])  # tag centre
P_WO = np.array([0.30, 0.0, 0.45])  # opening centre
R_IN, R_OUT = 0.15, 0.185
CABINET, SEAL, INSIDE = 235, 140, 55


def look_at(p_WC, target_W) -> RigidTransform:
    """A camera at ``p_WC`` looking at ``target_W`` (x right, y down, z forward; +z up)."""
    z = np.asarray(target_W, float) - p_WC
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), np.asarray(p_WC, float))


X_WC_FRONT = look_at(np.array([1.25, 0.25, 1.5]), [0.3, 0.0, 0.6])


def project_W(k: CameraIntrinsics, X_WC: RigidTransform, p_W) -> np.ndarray:
    """(col, row) = (x, y) pixels of world points, N × 2 (OpenCV order)."""
    p = np.atleast_2d(p_W)
    X = X_WC.inverse().GetAsMatrix4()
    p_C = p @ X[:3, :3].T + X[:3, 3]
    return np.column_stack([k.fx * p_C[:, 0] / p_C[:, 2] + k.cx,
                            k.fy * p_C[:, 1] / p_C[:, 2] + k.cy])


def _paste(canvas, texture, tex_px, world_pts, X_WC, k):
    """Warps ``texture`` into ``canvas`` given 4 texture pixels (col, row) and their 3D
    points."""
    # Texture pixel centres are integers, so the texture's outer edges are at −0.5, n − 0.5.
    tex_px = np.asarray(tex_px, np.float32)
    tex_px = np.where(tex_px > 0, tex_px + 0.5, -0.5)
    dst = project_W(k, X_WC, world_pts).astype(np.float32)
    H = cv2.getPerspectiveTransform(tex_px.astype(np.float32), dst)
    warped = cv2.warpPerspective(texture, H, (k.width, k.height), flags=cv2.INTER_LINEAR)
    mask = cv2.warpPerspective(np.full(texture.shape[:2], 255, np.uint8), H,
                               (k.width, k.height), flags=cv2.INTER_NEAREST)
    canvas[mask > 0] = warped[mask > 0]


DOOR_HALF, DOOR_S = 0.30, 1000.0  # door texture: ±0.3 m about O, 1000 px/m


def door_texture(patch=None) -> np.ndarray:
    """The front face about O, face-on (col along +y of W... see below), RGB.

    Texture column c ↦ y_O = (c − c0) / s, row r ↦ z_O = −(r − c0) / s, where O is the
    opening frame as the washer model defines it *for a washer facing +x*: here the front
    looks along +x of W, so +y of O is +y of W. ``patch`` = (y0, y1, z0, z1, rgb): a
    rectangle in O coordinates (metres) drawn over everything, a garment across the rim.
    """
    n = int(2 * DOOR_HALF * DOOR_S) + 1
    c0 = (n - 1) / 2
    tex = np.full((n, n, 3), CABINET, np.uint8)
    cv2.circle(tex, (int(c0), int(c0)), int(R_OUT * DOOR_S), (SEAL,) * 3, -1, cv2.LINE_AA)
    cv2.circle(tex, (int(c0), int(c0)), int(R_IN * DOOR_S), (INSIDE,) * 3, -1, cv2.LINE_AA)
    if patch is not None:
        y0, y1, z0, z1, rgb = patch
        cv2.rectangle(tex, (round(c0 + y0 * DOOR_S), round(c0 - z1 * DOOR_S)),
                      (round(c0 + y1 * DOOR_S), round(c0 - z0 * DOOR_S)), rgb, -1)
    return tex


def tag_texture(cell_px: int = 40) -> np.ndarray:
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    marker = cv2.aruco.generateImageMarker(dictionary, 0, 8 * cell_px)
    marker = cv2.copyMakeBorder(marker, cell_px, cell_px, cell_px, cell_px,
                                cv2.BORDER_CONSTANT, value=255)
    return cv2.cvtColor(marker, cv2.COLOR_GRAY2RGB)


def washer_image(X_WC: RigidTransform = X_WC_FRONT, k: CameraIntrinsics = K, *, patch=None,
                 tag: bool = True) -> np.ndarray:
    """The constructed camera image of the washer's front and top (RGB uint8)."""
    img = np.full((k.height, k.width, 3), 90, np.uint8)
    # Front face (x = 0.30): texture corners → (0.30, y, z).
    door = door_texture(patch)
    n = door.shape[0] - 1
    h = DOOR_HALF
    _paste(img, door, [(0, 0), (n, 0), (n, n), (0, n)],
           P_WO + np.array([[0, -h, h], [0, h, h], [0, h, -h], [0, -h, -h]]), X_WC, k)
    # Top panel (z = 0.85), white, then the tag 1 mm above it.
    top = np.full((64, 64, 3), 245, np.uint8)
    _paste(img, top, [(0, 0), (63, 0), (63, 63), (0, 63)],
           np.array([[-0.3, 0.3, 0.85], [0.3, 0.3, 0.85], [0.3, -0.3, 0.85],
                     [-0.3, -0.3, 0.85]]), X_WC, k)
    if tag:
        t = tag_texture()
        m = t.shape[0] - 1
        s = 0.125 / 2  # with its white border
        # Image columns along the tag's +x (= +x of W), rows down along −y: top-left (−s, s).
        _paste(img, t, [(0, 0), (m, 0), (m, m), (0, m)],
               P_WT + np.array([[-s, s, 0], [s, s, 0], [s, -s, 0], [-s, -s, 0]]), X_WC, k)
    return img
