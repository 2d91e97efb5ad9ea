"""Flat outlines (m, counter-clockwise, pattern plane) of the garments and the flat pieces.

Garments are modelled as their flat front panel (one layer), which is what a camera sees
of a garment lying flat and what the grasp and ironing tasks act on; it halves the particle
count of a two-layer model. Sizes are a men's size M (chest 104 cm, i.e. 52 cm flat
pit-to-pit) and standard household textiles.
"""

from __future__ import annotations

import numpy as np


def rectangle_outline(width_m: float, height_m: float) -> np.ndarray:
    """Axis-aligned rectangle centred at the origin."""
    w, h = width_m / 2, height_m / 2
    return np.array([[-w, -h], [w, -h], [w, h], [-w, h]])


def isosceles_triangle_outline(base_m: float, side_m: float) -> np.ndarray:
    """Triangle with the base on the u axis, apex on +v, centroid at the origin."""
    if side_m <= base_m / 2:
        raise ValueError(f"side_m ({side_m}) must exceed half of base_m ({base_m})")
    apex = np.sqrt(side_m**2 - (base_m / 2) ** 2)
    tri = np.array([[-base_m / 2, 0.0], [base_m / 2, 0.0], [0.0, apex]])
    return tri - tri.mean(axis=0)


def circle_outline(diameter_m: float, spacing_m: float) -> np.ndarray:
    """Regular polygon inscribed in the circle with sides no longer than ``spacing_m``."""
    n = max(12, int(np.ceil(np.pi * diameter_m / spacing_m)))
    a = 2 * np.pi * np.arange(n) / n
    return 0.5 * diameter_m * np.column_stack([np.cos(a), np.sin(a)])


def _neck_arc(neck_half_width: float, neck_depth: float, top: float, n: int) -> np.ndarray:
    """Neckline from the right shoulder seam to the left one, dipping ``neck_depth``."""
    a = np.linspace(0.0, np.pi, n)
    return np.column_stack([neck_half_width * np.cos(a), top - neck_depth * np.sin(a)])


def shirt_outline(
    chest_half_m: float = 0.26,
    length_m: float = 0.72,
    shoulder_half_m: float = 0.23,
    armhole_m: float = 0.22,
    sleeve_m: float = 0.20,
    sleeve_angle_deg: float = 30.0,
    neck_half_m: float = 0.09,
    neck_depth_m: float = 0.08,
) -> np.ndarray:
    """Front panel of a short-sleeved shirt; hem on v = 0, neck at v = ``length_m``."""
    top = length_m
    shoulder = np.array([shoulder_half_m, top - 0.03])
    armpit = np.array([chest_half_m, top - armhole_m])
    c, s = np.cos(np.radians(sleeve_angle_deg)), np.sin(np.radians(sleeve_angle_deg))
    d = np.array([c, -s])
    sleeve_top = shoulder + sleeve_m * d
    sleeve_under = armpit + 0.65 * sleeve_m * d
    right = [np.array([chest_half_m, 0.0]), armpit, sleeve_under, sleeve_top, shoulder]
    neck = _neck_arc(neck_half_m, neck_depth_m, top, 9)
    mirror = np.array([-1.0, 1.0])
    left = [p * mirror for p in reversed(right)]
    return np.concatenate([np.array(right), neck, np.array(left)])


def trousers_outline(
    waist_half_m: float = 0.21,
    hip_half_m: float = 0.25,
    length_m: float = 1.02,
    rise_m: float = 0.28,
    hem_width_m: float = 0.20,
) -> np.ndarray:
    """Front of a pair of trousers; leg hems on v = 0, waist at v = ``length_m``."""
    crotch = length_m - rise_m
    inner = hip_half_m - hem_width_m + 0.01
    hip_v = length_m - 0.20
    return np.array([
        [-hip_half_m, 0.0], [-inner, 0.0], [0.0, crotch], [inner, 0.0], [hip_half_m, 0.0],
        [hip_half_m, hip_v], [waist_half_m, length_m], [-waist_half_m, length_m],
        [-hip_half_m, hip_v],
    ])


def skirt_outline(waist_half_m: float = 0.18, hem_half_m: float = 0.28,
                  length_m: float = 0.55) -> np.ndarray:
    """A-line skirt front; hem on v = 0, waist at v = ``length_m``."""
    return np.array([[-hem_half_m, 0.0], [hem_half_m, 0.0], [waist_half_m, length_m],
                     [-waist_half_m, length_m]])
