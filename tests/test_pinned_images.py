"""Images pinned bit for bit: every method on the shared meshes and the built-in scenes.

Reshaping the pipeline (bundles, one shading stage, the rasterizer's fill-rate work) must not change a
single pixel, normal or depth value. The checksums in `data/pinned_images.json` were taken from the code
before those changes; they are pinned per CPU (numba compiles for the host, and vector widths and the
rsqrt approximation differ between CPU families, which moves float32 results by an ulp). On a CPU with no
pinned set the test says so and skips; `SHADELAB_PIN_UPDATE=1 pytest tests/test_pinned_images.py` adds the
current CPU's set (do that only from a commit whose images are known to be right).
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

DATA = Path(__file__).parent / "data" / "pinned_images.json"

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
        rel = s["mesh"]["path"].split("shared/meshes/", 1)[1]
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


def _digest(frame) -> str:
    h = hashlib.sha256()
    for a in (frame.rgb8(), frame.color, frame.normal, frame.depth, frame.mask):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:20]


def current(meshes: Path) -> dict:
    out = {}
    for name, d in _scenes(meshes).items():
        sc = Scene.from_dict(d)
        from shadelab.mesh import load_mesh

        mesh = load_mesh(sc.mesh, sc.normals)
        for m in METHODS:
            out[f"{name}/{m}"] = _digest(shadelab.render(sc, m, mesh=mesh))
    return out


def test_images_unchanged(shared_meshes):
    pinned = json.loads(DATA.read_text()) if DATA.is_file() else {}
    cpu = _cpu()
    now = current(shared_meshes)
    if os.environ.get("SHADELAB_PIN_UPDATE") == "1":
        pinned[cpu] = now
        DATA.write_text(json.dumps(pinned, indent=1, sort_keys=True) + "\n")
        return
    if cpu not in pinned:
        pytest.skip(f"no images pinned for this CPU ({cpu}; pinned: {', '.join(pinned) or 'none'})")
    want = pinned[cpu]
    assert set(now) == set(want)
    changed = sorted(k for k in want if want[k] != now[k])
    assert not changed, f"{len(changed)} of {len(want)} images changed: {changed[:12]}"
