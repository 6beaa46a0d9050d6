"""Plane geometry shared by the tasks, the MPC, the filter and the drawings.

Pure functions, arrays in and arrays out: rotations, foot rectangles, the
convex hull of both feet as a polygon or as half-planes, the nearest point
of a convex polygon, the capture point, and the required distance.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = [
    "rot",
    "foot_polygon",
    "feet_corners",
    "convex_hull",
    "hull_halfplanes",
    "project_to_polygon",
    "polygon_edges",
    "capture_point",
    "required_distance",
]


def rot(yaw: float) -> np.ndarray:
    """2×2 rotation matrix of a yaw angle."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def foot_polygon(pose: Sequence[float], length: float, width: float) -> np.ndarray:
    """The four corners (4×2, counter-clockwise from front-left) of a foot at pose (x, y, yaw)."""
    x, y, yaw = (float(v) for v in np.asarray(pose, dtype=float).ravel()[:3])
    hl, hw = 0.5 * length, 0.5 * width
    local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
    return local @ rot(yaw).T + np.array([x, y])


def feet_corners(feet, half: np.ndarray) -> np.ndarray:
    """The 8 corners (8, 2) of both foot rectangles (half-sizes ``half``) of a :class:`~wpg_gym.gait.Feet`."""
    return np.vstack([foot_polygon(f, 2.0 * half[0], 2.0 * half[1]) for f in (feet.left, feet.right)])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Vertices (counter-clockwise) of the convex hull of 2-D points, by the monotone chain."""
    pts = sorted(map(tuple, np.round(np.asarray(points, dtype=float), 15)))

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def chain(seq) -> list:
        out: list = []
        for p in seq:
            while len(out) >= 2 and cross(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(pts), chain(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def hull_halfplanes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Convex hull of 2-D points as half-planes aᵢᵀ z ≤ bᵢ (unit, outward aᵢ)."""
    hull = convex_hull(points)
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.stack([edges[:, 1], -edges[:, 0]], 1)  # outward for a CCW polygon
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    offs = np.einsum("ij,ij->i", normals, hull)
    return normals, offs


def project_to_polygon(z: np.ndarray, vertices: np.ndarray, edges: np.ndarray | None = None) -> np.ndarray:
    """The point of a convex polygon (CCW vertices) nearest to z.

    edges: the polygon's edge vectors when kept (:func:`polygon_edges` of the vertices)."""
    z = np.asarray(z, dtype=float)
    a = vertices
    e = polygon_edges(vertices) if edges is None else edges
    if np.all(e[:, 0] * (z[1] - a[:, 1]) - e[:, 1] * (z[0] - a[:, 0]) >= 0):
        return z.copy()  # inside (left of every edge)
    t = np.clip(np.einsum("ij,ij->i", z - a, e) / np.maximum(np.einsum("ij,ij->i", e, e), 1e-300), 0.0, 1.0)
    q = a + t[:, None] * e
    return q[int(np.argmin(np.einsum("ij,ij->i", q - z, q - z)))]


def polygon_edges(vertices: np.ndarray) -> np.ndarray:
    """The edge vectors (K, 2) of a polygon, vertex i to vertex i + 1 (the last to the first)."""
    return np.roll(vertices, -1, axis=0) - vertices


def capture_point(c6: np.ndarray, w: float) -> np.ndarray:
    """ξ = c + ċ/ω of a CoM state [x, ẋ, ẍ, y, ẏ, ÿ] (or of the last axis of a stack of them)."""
    c6 = np.asarray(c6)
    return np.stack([c6[..., 0] + c6[..., 1] / w, c6[..., 3] + c6[..., 4] / w], axis=-1)


def required_distance(radius: float, robot_radius: float, safety_margin: float) -> float:
    """The CoM distance to keep from an obstacle's boundary: its radius + the robot's + the margin."""
    return radius + robot_radius + safety_margin
