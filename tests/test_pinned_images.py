"""Images pinned: every method on the shared meshes and the built-in scenes, before and after reshaping.

Reshaping the pipeline (bundles, one shading stage, the rasterizer's fill-rate work) must not change what
is drawn. `data/pinned_images.npz` holds, per image, taken from the code before those changes: the
coverage and the depth exactly (as hashes), and the 8-bit image and the normals as means over an 8 x 8 grid
of blocks, which must agree to 0.005 levels and 1e-6.

Why not every value exactly: numba's machine code for the same source differs at the ulp level with the
compile history (a kernel compiled in this process, or loaded from its cache, or compiled after its
callees were loaded from the cache). Measured on the code before the change, for one 512x384 frame of
`binary:k=2`: 15K normal components moved by <= 2.4e-7 and 2 pixels by 1 level between a fresh compile
and a cached one; depth and coverage never moved. A block mean moves by < 1e-7 (normals) and 2.5e-4
levels per flipped pixel, while a wrong span of 7 pixels by 20 levels moves it by 0.03.

The set is pinned per CPU (numba compiles for the host: vector widths and the rsqrt approximation
differ between CPU families). On a CPU with no pinned set the test skips and says so;
`SHADELAB_PIN_UPDATE=1 pytest tests/test_pinned_images.py` adds the current CPU's set (only from a
commit whose images are known to be right).
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pytest

import shadelab
from shadelab.scene import Scene, default_scene_dict

DATA = Path(__file__).parent / "data" / "pinned_images.npz"
GRID = 8
RGB_TOL = 0.005
NORMAL_TOL = 1e-6

METHODS = ("flat", "gouraud", "phong", "phong-scalar", "slerp", "binary:k=1", "binary:k=2",
           "binary:k=2,tail=exact", "binary:k=3,divisor=shared", "binary:k=5,tail=exact,divisor=shared",
           "equal-angle", "equal-angle:k=2")


def _cpu() -> str:
    import llvmlite.binding as llvm

    feats = llvm.get_host_cpu_features().flatten()
    return f"{llvm.get_host_cpu_name()}-{hashlib.sha1(feats.encode()).hexdigest()[:8]}"


def _scenes(meshes: Path) -> dict:
    d = default_scene_dict()
    out = {"teapot": d}
    t = json.loads(json.dumps(d))
    t.update(viewer="infinite", interpolation="affine", normals="flat",
             lights=[{"type": "directional", "direction": [0.3, -0.5, -1.0], "color": [1, 0.9, 0.8]},
                     {"type": "point", "position": [2, 1, 3], "color": [0.3, 0.3, 0.5]}])
    t["image"] = {"width": 300, "height": 200, "background": [0.3, 0.2, 0.1]}
    out["teapot-affine"] = t
    near = json.loads(json.dumps(d))  # the near plane cuts through the teapot
    near["camera"].update(eye=[0.2, 0.3, 1.1], near=0.9)
    near["image"] = {"width": 256, "height": 256}
    out["teapot-near"] = near
    ex = Path(__file__).resolve().parents[1] / "examples"
    sizes = {"spot": (384, 384), "bunny": (512, 384), "sphere-lowpoly": (256, 256), "armadillo": (512, 512)}
    for name, (w, h) in sizes.items():
        s = json.loads((ex / f"{name}.json").read_text())
        rel = s["mesh"]["path"].split("${SHADELAB_MESHES}/", 1)[1]
        s["mesh"]["path"] = str(meshes / rel)
        s["image"]["width"], s["image"]["height"] = w, h
        out[name] = s
    cb = json.loads(json.dumps(d))
    cb.update(mesh={"path": str(meshes / "cornell-box" / "CornellBox-Original.obj")}, normals="flat",
              transform={"rotate_deg": [0, 0, 0]})
    cb["camera"].update(eye=[0, 1.0, 3.4], target=[0, 1.0, 0])
    cb["image"] = {"width": 200, "height": 200}
    out["cornell-box"] = cb
    return out


def _sha(a) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()[:16]


def _blocks(a: np.ndarray) -> np.ndarray:
    """(GRID, GRID, C) means of a (H, W, C) array over a grid of blocks (float64)."""
    h, w = a.shape[:2]
    ys = np.linspace(0, h, GRID + 1).astype(int)
    xs = np.linspace(0, w, GRID + 1).astype(int)
    out = np.empty((GRID, GRID, a.shape[2]))
    for i in range(GRID):
        for j in range(GRID):
            out[i, j] = a[ys[i]:ys[i + 1], xs[j]:xs[j + 1]].reshape(-1, a.shape[2]).astype(np.float64).mean(axis=0)
    return out


def _record(frame) -> dict:
    return {"mask": _sha(frame.mask), "depth": _sha(frame.depth), "rgb8": _sha(frame.rgb8()),
            "normal": _sha(frame.normal), "rgb_blocks": _blocks(frame.rgb8()), "normal_blocks": _blocks(frame.normal)}


def current(meshes: Path) -> dict:
    out = {}
    for name, d in _scenes(meshes).items():
        sc = Scene.from_dict(d)
        from shadelab.mesh import load_mesh

        mesh = load_mesh(sc.mesh, sc.normals)
        for m in METHODS:
            out[f"{name}/{m}"] = _record(shadelab.render(sc, m, mesh=mesh))
    return out


def _save(pinned: dict) -> None:
    flat = {}
    for cpu, cases in pinned.items():
        for case, rec in cases.items():
            for k, v in rec.items():
                flat[f"{cpu}|{case}|{k}"] = np.asarray(v, np.float32 if k.endswith("blocks") else None)
    np.savez_compressed(DATA, **flat)


def _load() -> dict:
    if not DATA.is_file():
        return {}
    out: dict = {}
    with np.load(DATA) as d:
        for key in d.files:
            cpu, case, k = key.split("|")
            v = d[key]
            out.setdefault(cpu, {}).setdefault(case, {})[k] = v if k.endswith("blocks") else str(v)
    return out


def test_images_unchanged(shared_meshes):
    pinned = _load()
    cpu = _cpu()
    now = current(shared_meshes)
    if os.environ.get("SHADELAB_PIN_UPDATE") == "1":
        pinned[cpu] = now
        _save(pinned)
        return
    if cpu not in pinned:
        pytest.skip(f"no images pinned for this CPU ({cpu}; pinned: {', '.join(pinned) or 'none'})")
    want = pinned[cpu]
    assert set(now) == set(want)
    bad = []
    for case in sorted(want):
        w, n = want[case], now[case]
        for k in ("mask", "depth"):
            if w[k] != n[k]:
                bad.append(f"{case}: {k} changed")
        d = float(np.abs(n["rgb_blocks"] - w["rgb_blocks"]).max())
        if d > RGB_TOL:
            bad.append(f"{case}: 8-bit image moved by {d:.4f} levels in a block")
        d = float(np.abs(n["normal_blocks"] - w["normal_blocks"]).max())
        if d > NORMAL_TOL:
            bad.append(f"{case}: normals moved by {d:.2e} in a block")
    assert not bad, f"{len(bad)} differences: {bad[:12]}"
