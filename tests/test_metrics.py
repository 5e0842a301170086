"""shadelab.metrics.compare: identical frames, known perturbations, coverage and missing normals."""
from __future__ import annotations

import math

import numpy as np
import pytest

from shadelab.frame import Frame
from shadelab.metrics import compare


def _frame(h=8, w=10, normals=True, seed=0):
    rng = np.random.default_rng(seed)
    color = (rng.integers(10, 240, (h, w, 3)) / np.float32(255)).astype(np.float32)
    mask = np.ones((h, w), bool)
    mask[0, :] = False  # background row
    color[~mask] = 0.0
    n = rng.normal(size=(h, w, 3))
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    normal = n.astype(np.float32) if normals else np.zeros((h, w, 3), np.float32)
    normal[~mask] = 0.0
    return Frame(color=color, depth=np.where(mask, 0.5, 1.0).astype(np.float32), mask=mask, normal=normal)


def _copy(f, **kw):
    d = dict(color=f.color.copy(), depth=f.depth.copy(), mask=f.mask.copy(), normal=f.normal.copy())
    d.update(kw)
    return Frame(**d)


def test_identical():
    f = _frame()
    r = compare(f, _copy(f))
    assert r["psnr_db"] == math.inf
    assert r["level_max"] == 0 and r["level_mean"] == 0.0 and r["frac_over_1"] == 0.0
    assert r["angle_max_deg"] == 0.0 and r["angle_mean_deg"] == 0.0 and r["angle_p99_deg"] == 0.0
    assert r["pixels"] == 70 and r["coverage_mismatch"] == 0


def test_known_colour_perturbation():
    f = _frame()
    g = _copy(f)
    # +3 levels on the red channel of 7 covered pixels, +1 level on the green channel of 14 others
    lv = np.float32(1 / 255)
    g.color[1, :7, 0] += 3 * lv
    g.color[2, :, 1] += lv
    g.color[3, :4, 1] += lv
    r = compare(g, f)
    assert r["level_max"] == 3
    assert r["level_mean"] == pytest.approx((7 * 3 + 14 * 1) / (70 * 3))
    assert r["frac_over_1"] == pytest.approx(7 / 70)
    mse = (7 * 9 + 14 * 1) / (80 * 3)
    assert r["psnr_db"] == pytest.approx(10 * math.log10(255 ** 2 / mse))
    assert r["angle_max_deg"] == 0.0


def test_known_normal_rotation():
    f = _frame()
    g = _copy(f)
    # rotate the normals of 7 pixels by 2 degrees about an axis perpendicular to each
    idx = (np.full(7, 5), np.arange(7))
    n = f.normal[idx].astype(np.float64)
    p = np.cross(n, [0.0, 0.0, 1.0])
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    t = np.radians(2.0)
    g.normal[idx] = (np.cos(t) * n + np.sin(t) * p).astype(np.float32)
    r = compare(g, f)
    assert r["angle_max_deg"] == pytest.approx(2.0, abs=1e-4)
    assert r["angle_mean_deg"] == pytest.approx(2.0 * 7 / 70, abs=1e-4)
    assert r["angle_p99_deg"] == pytest.approx(2.0, abs=1e-4)  # 7 of 70 pixels is more than 1 %
    assert r["level_max"] == 0


def test_no_normals_and_coverage():
    f = _frame()
    g = _copy(f, normal=np.zeros_like(f.normal))
    g.mask[1, :3] = False
    g.color[1, :3] = 0.0
    r = compare(g, f)
    assert r["angle_max_deg"] is None and r["angle_mean_deg"] is None and r["angle_p99_deg"] is None
    assert r["pixels"] == 67 and r["coverage_mismatch"] == 3
    assert r["psnr_db"] < math.inf  # the uncovered pixels differ in the whole-image PSNR
    with pytest.raises(ValueError):
        compare(_frame(h=4), f)


def test_rendered_frames():
    """On real frames: phong against itself is exact; gouraud has no normals."""
    from shadelab.renderer import render

    scene = {"version": 1, "mesh": {"primitive": "sphere", "subdivisions": 1},
             "camera": {"eye": [0, 0, 3], "target": [0, 0, 0]}, "image": {"width": 64, "height": 64}}
    a = render(scene, "phong")
    r = compare(render(scene, "phong"), a)
    assert r["psnr_db"] == math.inf and r["angle_max_deg"] == 0.0 and r["pixels"] == int(a.mask.sum())
    r = compare(render(scene, "gouraud"), a)
    assert r["angle_max_deg"] is None and r["level_max"] > 0
