"""Accuracy of a frame against a reference frame (usually `phong`): normal angle and 8-bit colour errors.

`compare(frame, reference)` looks at the pixels covered in both frames (`mask`):

- angle_max_deg / angle_mean_deg / angle_p99_deg: angle between the two unit normals, atan2(|u x r|, u . r) in
  float64, in degrees; None when either frame has no normals (methods that do not interpolate normals, such as
  gouraud and flat, leave `Frame.normal` zero).
- level_max / level_mean: |difference| of the 8-bit images (`Frame.rgb8`, SCENE.md's rounding), per channel, in
  levels: the largest, and the mean over covered pixels and channels.
- frac_over_1: fraction of covered pixels where some channel differs by more than 1 level.
- psnr_db: PSNR of the 8-bit images over the whole image (all pixels, all channels; peak 255); inf when the
  images are identical.
- pixels: pixels covered in both; coverage_mismatch: pixels covered in exactly one of the two.
"""
from __future__ import annotations

import math

import numpy as np


def _angles_deg(u: np.ndarray, r: np.ndarray) -> np.ndarray:
    u = np.asarray(u, np.float64)
    r = np.asarray(r, np.float64)
    cross = np.cross(u, r)
    return np.degrees(np.arctan2(np.sqrt(np.sum(cross * cross, axis=-1)), np.sum(u * r, axis=-1)))


def _has_normals(frame, mask) -> bool:
    n = getattr(frame, "normal", None)
    return n is not None and bool(np.any(n[mask] != 0))


def compare(frame, reference) -> dict:
    """Errors of `frame` against `reference` (both `shadelab.Frame` of the same size); see the module doc."""
    if frame.color.shape != reference.color.shape:
        raise ValueError(f"compare: frame sizes differ: {frame.width}x{frame.height} vs "
                         f"{reference.width}x{reference.height}")
    both = frame.mask & reference.mask
    npx = int(both.sum())
    a8 = frame.rgb8().astype(np.int32)
    b8 = reference.rgb8().astype(np.int32)
    diff = np.abs(a8 - b8)
    mse = float(np.mean((a8 - b8).astype(np.float64) ** 2))
    psnr = math.inf if mse == 0.0 else 10.0 * math.log10(255.0 ** 2 / mse)
    out = {
        "pixels": npx,
        "coverage_mismatch": int((frame.mask ^ reference.mask).sum()),
        "psnr_db": psnr,
        "angle_max_deg": None,
        "angle_mean_deg": None,
        "angle_p99_deg": None,
        "level_max": 0,
        "level_mean": 0.0,
        "frac_over_1": 0.0,
    }
    if npx:
        d = diff[both]  # (npx, 3)
        out["level_max"] = int(d.max())
        out["level_mean"] = float(d.mean())
        out["frac_over_1"] = float(np.mean(d.max(axis=1) > 1))
        if _has_normals(frame, both) and _has_normals(reference, both):
            ang = _angles_deg(frame.normal[both], reference.normal[both])
            out["angle_max_deg"] = float(ang.max())
            out["angle_mean_deg"] = float(ang.mean())
            out["angle_p99_deg"] = float(np.percentile(ang, 99))
    return out
