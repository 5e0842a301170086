"""Accuracy of one image against another: the one 8-bit comparison every part of shadelab uses.

`image_diff(a, b)` compares two 8-bit images (frames or arrays) channel by channel; `compare(frame,
reference)` adds what only frames have (coverage, normals). The report, the sweep, the OpenGL agreement
check and the benchmarks all call these two, so a "level" or a "PSNR" means the same thing everywhere:

- level_max / level_mean / level_p99: |difference| of the 8-bit images (SCENE.md's rounding) in levels,
  the largest channel difference per pixel for max and p99, every channel for the mean; over `where`;
- frac_over_1 / frac_over_2 / frac_over_8: fraction of those pixels whose largest channel difference is
  more than 1 / 2 / 8 levels;
- psnr_db: PSNR over the whole image (every pixel and channel, peak 255), inf when identical.

`compare` measures over the pixels covered in both frames and adds:
- angle_max_deg / angle_mean_deg / angle_p99_deg: angle between the two unit normals, atan2(|u x r|, u . r)
  in float64, in degrees; None when either frame has no normals (gouraud and flat leave `Frame.normal` 0);
- pixels: pixels covered in both; coverage_mismatch: pixels covered in exactly one.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import ShadelabError
from .frame import Frame, to_rgb8


def as_rgb8(x) -> np.ndarray:
    """A Frame, or an (H, W, 3) array (uint8 as is, float in [0, 1] by the 8-bit rule), as uint8."""
    if isinstance(x, Frame):
        return x.rgb8()
    a = np.asarray(x)
    return a if a.dtype == np.uint8 else to_rgb8(a)


def level_map(a, b) -> np.ndarray:
    """(H, W) int16: the largest channel difference per pixel, in 8-bit levels."""
    return largest_channel(_abs_diff(a, b))


def largest_channel(d: np.ndarray) -> np.ndarray:
    """(H, W) largest of the channels of (H, W, C) `d` (as `d.max(axis=-1)`, which numpy reduces slowly
    over so short an axis: 16 ms against 0.6 ms at 512 x 512); 2-D `d` as it is."""
    if d.ndim != 3:
        return d
    out = d[..., 0].copy()
    for c in range(1, d.shape[-1]):
        np.maximum(out, d[..., c], out=out)
    return out


def _abs_diff(a, b) -> np.ndarray:
    x, y = as_rgb8(a).astype(np.int16), as_rgb8(b).astype(np.int16)
    if x.shape != y.shape:
        raise ShadelabError(f"compare: images differ in size: {x.shape[1]}x{x.shape[0]} vs "
                            f"{y.shape[1]}x{y.shape[0]}")
    return np.abs(x - y)


def psnr_db(d: np.ndarray) -> float:
    """PSNR (peak 255) of absolute 8-bit differences `d`; inf when all are 0."""
    mse = float(np.mean(d.astype(np.float64) ** 2)) if d.size else 0.0
    return math.inf if mse == 0.0 else 10.0 * math.log10(255.0 ** 2 / mse)


def image_diff(a, b, where: np.ndarray | None = None) -> dict:
    """The 8-bit figures of the module doc for images a and b; level and fraction figures over the pixels
    of `where` (default: every pixel), PSNR over the whole image."""
    d = _abs_diff(a, b)
    per_px = largest_channel(d)
    sel = per_px if where is None else per_px[where]
    chans = d if where is None else d[where]
    out = {"psnr_db": psnr_db(d), "level_max": 0, "level_mean": 0.0, "level_p99": 0.0,
           "frac_over_1": 0.0, "frac_over_2": 0.0, "frac_over_8": 0.0}
    if sel.size:
        out.update(level_max=int(sel.max()), level_mean=float(chans.mean()),
                   level_p99=float(np.percentile(sel, 99)),
                   frac_over_1=float(np.mean(sel > 1)), frac_over_2=float(np.mean(sel > 2)),
                   frac_over_8=float(np.mean(sel > 8)))
    return out


def angle_map_deg(frame: Frame, reference: Frame) -> np.ndarray | None:
    """(H, W) float32 angle between the two frames' normals in degrees, NaN where either has none or a
    pixel is not covered in both; None when either frame carries no normals at all (e.g. Gouraud)."""
    _same_size(frame, reference)
    if not (has_normals(frame) and has_normals(reference)):
        return None
    a = frame.normal.astype(np.float64)
    b = reference.normal.astype(np.float64)
    ok = np.any(a != 0, axis=-1) & np.any(b != 0, axis=-1) & frame.mask & reference.mask
    ang = np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.einsum("hwc,hwc->hw", a, b)))
    return np.where(ok, ang, np.nan).astype(np.float32)


def has_normals(frame: Frame, where: np.ndarray | None = None) -> bool:
    n = frame.normal
    return n is not None and bool(np.any(n if where is None else n[where]))


def _same_size(a: Frame, b: Frame) -> None:
    for name, f in (("frame", a), ("reference", b)):
        if not isinstance(f, Frame):
            raise ShadelabError(f"compare: {name} must be a Frame (from shadelab.render), got {type(f).__name__}")
    if a.color.shape != b.color.shape:
        raise ShadelabError(f"compare: frame sizes differ: {a.width}x{a.height} vs {b.width}x{b.height}")


def compare(frame: Frame, reference: "Frame | str", *, scene=None, mesh=None) -> dict:
    """Errors of `frame` against `reference` (frames of the same size); see the module doc.

    `reference` may also be a method spec ("truth", "phong"): it is then rendered for `scene` (the scene
    `frame` was rendered from; `mesh` its loaded mesh, else the scene's), one frame more."""
    if isinstance(reference, str):
        reference = render_reference(reference, frame, scene, mesh)
    _same_size(frame, reference)
    both = frame.mask & reference.mask
    npx = int(both.sum())
    out = {"pixels": npx, "coverage_mismatch": int((frame.mask ^ reference.mask).sum()),
           **image_diff(frame, reference, where=both),
           "angle_max_deg": None, "angle_mean_deg": None, "angle_p99_deg": None}
    if npx and has_normals(frame, both) and has_normals(reference, both):
        u = frame.normal[both].astype(np.float64)
        r = reference.normal[both].astype(np.float64)
        ang = np.degrees(np.arctan2(np.linalg.norm(np.cross(u, r), axis=-1), np.sum(u * r, axis=-1)))
        out.update(angle_max_deg=float(ang.max()), angle_mean_deg=float(ang.mean()),
                   angle_p99_deg=float(np.percentile(ang, 99)))
    return out


def render_reference(spec: str, frame: Frame, scene, mesh=None) -> Frame:
    """The reference frame named by `spec` for `frame`'s scene (see `compare`)."""
    from .renderer import Renderer, as_scene

    if scene is None:
        raise ShadelabError(f"compare: reference {spec!r} is a method: give scene= (the scene the frame was "
                            f"rendered from) to render it")
    sc = as_scene(scene)
    if (sc.image.width, sc.image.height) != (frame.width, frame.height):
        raise ShadelabError(f"compare: the scene draws {sc.image.width}x{sc.image.height}, the frame is "
                            f"{frame.width}x{frame.height}")
    with Renderer(sc, mesh=mesh) as r:
        return r.render(spec)
