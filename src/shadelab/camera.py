"""Model, view and projection matrices and the viewport, exactly as SCENE.md (gluLookAt, gluPerspective).

All matrices are float64 4x4 numpy arrays acting on column vectors (OpenGL convention: p' = M @ p).
Window coordinates snap to 1/SUBPIXEL pixel, as GPUs and llvmpipe do (SCENE.md allows it); the rasterizer's
fixed-point edge functions work in these units.
"""
from __future__ import annotations

import math

import numpy as np

#: Window coordinates are snapped to 1/SUBPIXEL pixel (fixed point).
SUBPIXEL = 256


def _rot_x(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]], dtype=np.float64)


def _rot_y(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]], dtype=np.float64)


def _rot_z(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=np.float64)


def model_matrix(scale, rotate_deg, translate) -> np.ndarray:
    """M = T · Rz · Ry · Rx · S (angles in degrees; scale a number or 3 numbers)."""
    sx, sy, sz = (scale, scale, scale) if np.isscalar(scale) else tuple(scale)
    s = np.diag([float(sx), float(sy), float(sz), 1.0])
    t = np.eye(4)
    t[:3, 3] = np.asarray(translate, dtype=np.float64)
    rx, ry, rz = rotate_deg
    return t @ _rot_z(rz) @ _rot_y(ry) @ _rot_x(rx) @ s


def normal_matrix(model: np.ndarray) -> np.ndarray:
    """Inverse transpose of the model matrix's upper 3x3: transforms normals."""
    return np.linalg.inv(model[:3, :3]).T


def look_at(eye, target, up) -> np.ndarray:
    """Right-handed view matrix, as gluLookAt."""
    eye = np.asarray(eye, dtype=np.float64)
    f = np.asarray(target, dtype=np.float64) - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, np.asarray(up, dtype=np.float64))
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """Symmetric perspective projection, as gluPerspective."""
    f = 1.0 / math.tan(math.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def forward(eye, target) -> np.ndarray:
    """Unit view direction of the camera (target - eye); an infinite viewer uses V = -forward."""
    f = np.asarray(target, dtype=np.float64) - np.asarray(eye, dtype=np.float64)
    return f / np.linalg.norm(f)


def viewport(ndc_xy: np.ndarray, width: int, height: int) -> np.ndarray:
    """NDC x, y -> window coordinates with image row 0 at the top: x_w = (x+1)W/2, y_w = (1-y)H/2."""
    out = np.empty_like(ndc_xy, dtype=np.float64)
    out[..., 0] = (ndc_xy[..., 0] + 1.0) * (width / 2.0)
    out[..., 1] = (1.0 - ndc_xy[..., 1]) * (height / 2.0)
    return out
