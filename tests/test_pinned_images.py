"""Images pinned: every method on the shared meshes and the built-in scenes, before and after reshaping.

Reshaping the pipeline (bundles, one shading stage, the rasterizer's fill-rate work) must not change what
is drawn. Two files in `data/`, both written by `tools/pin_images.py` (which refuses to write a pin whose
images fail this test, unless told the change is meant):

- `pinned_images.npz`, per CPU: per image the coverage and the depth as hashes, and the 8-bit image and
  the normals as means over an 8 x 8 grid of blocks;
- `pinned_pixels.npz`, from one CPU (its name inside): per scene the coverage and the float32 depth, per
  image the 8-bit colours, pixel by pixel.

On a CPU with a pinned set (exact checks): coverage equal, depth equal (or, where its hash moved, within
DEPTH_ULPS of the pixel pin: the band kernel may change depth at the ulp level), block means within 0.005
levels and 1e-6. Why not every value exactly: numba's machine code for the same source differs at the ulp
level with the compile history (a kernel compiled in this process, or loaded from its cache, or compiled
after its callees were loaded from the cache). Measured on the code before the change, for one 512x384
frame of `binary:k=2`: 15K normal components moved by <= 2.4e-7 and 2 pixels by 1 level between a fresh
compile and a cached one; depth and coverage never moved. A block mean moves by < 1e-7 (normals) and
2.5e-4 levels per flipped pixel, while a wrong span of 7 pixels by 20 levels moves it by 0.03.

On any other CPU (numba compiles for the host, or for NUMBA_CPU_NAME: vector widths, FMA contraction and
the rsqrt approximation differ) the images are compared with the pixel pin within tolerances stated
below (OTHER_CPU) and measured in tools/pin_images.py's docstring. The test never skips for want of a
pinned CPU.
"""
from __future__ import annotations

import hashlib
import json
import lzma
from pathlib import Path

import numpy as np
import pytest

import shadelab
from shadelab.scene import Scene, default_scene_dict

DATA = Path(__file__).parent / "data" / "pinned_images.npz"
PIXELS = Path(__file__).parent / "data" / "pinned_pixels.npz"
GRID = 8
RGB_TOL = 0.005
NORMAL_TOL = 1e-6

METHODS = ("flat", "gouraud", "phong", "phong-scalar", "slerp", "binary:k=1", "binary:k=2",
           "binary:k=2,tail=exact", "binary:k=3,divisor=shared", "binary:k=5,tail=exact,divisor=shared",
           "equal-angle", "equal-angle:k=2")


def _cpu() -> str:
    """The CPU numba compiles for: the host's name and features, or NUMBA_CPU_NAME/NUMBA_CPU_FEATURES."""
    import llvmlite.binding as llvm
    import numba

    name = numba.config.CPU_NAME or llvm.get_host_cpu_name()
    feats = numba.config.CPU_FEATURES if numba.config.CPU_NAME else llvm.get_host_cpu_features().flatten()
    return f"{name}-{hashlib.sha1((feats or '').encode()).hexdigest()[:8]}"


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
    """What is pinned of one image; the keys starting with "px_" are the pixels (pinned_pixels.npz)."""
    rgb = frame.rgb8()
    return {"mask": _sha(frame.mask), "depth": _sha(frame.depth), "rgb8": _sha(rgb),
            "normal": _sha(frame.normal), "rgb_blocks": _blocks(rgb), "normal_blocks": _blocks(frame.normal),
            "px_rgb8": rgb, "px_mask": frame.mask.copy(), "px_depth": frame.depth.copy()}


def current(meshes: Path) -> dict:
    out = {}
    for name, d in _scenes(meshes).items():
        sc = Scene.from_dict(d)
        from shadelab.mesh import load_mesh

        mesh = load_mesh(sc.mesh, sc.normals)
        for m in METHODS:
            out[f"{name}/{m}"] = _record(shadelab.render(sc, m, mesh=mesh))
    return out


# --------------------------------------------------------------------------- the files

#: Tolerances against the pixel pin on a CPU other than the one that made it. Measured (tools/pin_images.py
#: --check, numba compiling for `generic` x86-64, no FMA and SSE2 vectors, against the pin of the AMD EPYC
#: `znver3` VM, AVX2 and FMA): coverage and depth identical in all 96 images, no pixel more than 1 level
#: off, block means within 0.0032 levels and 1.1e-7 (normals); and the `rocketlake` (AVX-512) set's block means
#: agree with `znver3`'s within 0.0032 levels and 1e-7, coverage and depth hashes equal. The limits leave
#: room for rounding on other targets (rsqrt approximations, vector widths) and none for a wrong span, a
#: moved edge or a lost triangle.
OTHER_CPU = {
    # an ulp in the float32 vertex transform can move an edge across a pixel centre now and then; an edge
    # moved by one pixel along 48 pixels is 1.8e-4 of a 512 x 512 image
    "mask_pixels": 0.0001,     # largest fraction of the image's pixels covered in one image only
    "level_1_pixels": 0.001,   # largest fraction of the pixels covered in both more than 1 level off
    # binary's and equal-angle's fallbacks branch on thresholds and could take the other side on a pixel
    # or two; a wrong span of 7 pixels is 7 of them
    "level_8_count": 2,        # pixels more than 8 levels off
    "normal_blocks": 1e-5,     # largest move of a block mean of the normals (measured 1.1e-7)
    "rgb_blocks": 0.02,        # ... of the 8-bit colours (only where the pixel pin lacks the image)
}
#: Depth, wherever it is compared pixel by pixel (another CPU, or a depth whose hash moved): float32 steps.
DEPTH_ULPS = 8


def _save(pinned: dict) -> None:
    flat = {}
    for cpu, cases in pinned.items():
        for case, rec in cases.items():
            for k, v in rec.items():
                if not k.startswith("px_"):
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


def _pack(a: np.ndarray) -> np.ndarray:
    return np.frombuffer(lzma.compress(np.ascontiguousarray(a).tobytes(), preset=9), np.uint8)


def _unpack(b: np.ndarray, dtype, shape) -> np.ndarray:
    return np.frombuffer(lzma.decompress(b.tobytes()), dtype).reshape(shape)


def _save_pixels(cpu: str, now: dict) -> None:
    """The pixel pin from `now`: per scene its coverage and depth (every method draws the same), per image
    its colours as the difference from the scene's phong image (mostly zeros), LZMA-packed (1.2 MB)."""
    flat = {"_cpu": np.asarray(cpu)}
    for case, rec in now.items():
        scene, method = case.split("/", 1)
        ref = now[f"{scene}/phong"]["px_rgb8"]
        rgb = rec["px_rgb8"]
        flat[f"{case}|rgb8"] = _pack(rgb if method == "phong" else (rgb.astype(np.int16) - ref).astype(np.uint8))
        if f"{scene}|shape" not in flat:
            flat[f"{scene}|shape"] = np.asarray(rec["px_mask"].shape)
            flat[f"{scene}|mask"] = _pack(np.packbits(rec["px_mask"], axis=None))
            bits = np.ascontiguousarray(rec["px_depth"], np.float32).view(np.int32).ravel()
            flat[f"{scene}|depth"] = _pack(np.diff(bits, prepend=np.int32(0)))  # neighbours are close
    np.savez(PIXELS, **flat)


def _load_pixels() -> dict:
    """{"cpu": name, case: {"rgb8", "mask", "depth"}} of the pixel pin ({} without the file)."""
    if not PIXELS.is_file():
        return {}
    with np.load(PIXELS) as d:
        scenes = {}
        for key in d.files:
            if key.endswith("|shape"):
                sc = key.split("|")[0]
                h, w = (int(x) for x in d[key])
                mask = np.unpackbits(_unpack(d[f"{sc}|mask"], np.uint8, (-1,)), count=h * w).reshape(h, w)
                bits = np.cumsum(_unpack(d[f"{sc}|depth"], np.int32, (-1,)), dtype=np.int32)
                scenes[sc] = {"mask": mask.astype(bool), "depth": bits.view(np.float32).reshape(h, w)}
        out: dict = {"cpu": str(d["_cpu"])}
        for key in d.files:
            if key.endswith("|rgb8"):
                case = key.split("|")[0]
                sc, method = case.split("/", 1)
                h, w = scenes[sc]["mask"].shape
                out[case] = {"rgb8": _unpack(d[key], np.uint8, (h, w, 3)), **scenes[sc]}
        for case in [c for c in out if c != "cpu" and not c.endswith("/phong")]:
            ref = out[f"{case.split('/')[0]}/phong"]["rgb8"]
            out[case]["rgb8"] = (out[case]["rgb8"].astype(np.int16) + ref).astype(np.uint8)
    return out


# --------------------------------------------------------------------------- the comparison

def depth_ulps(a: np.ndarray, b: np.ndarray) -> int:
    """The largest distance between two float32 depth buffers in float32 steps (both in [0, 1])."""
    ia = np.ascontiguousarray(a, np.float32).view(np.int32).astype(np.int64)
    ib = np.ascontiguousarray(b, np.float32).view(np.int32).astype(np.int64)
    return int(np.abs(ia - ib).max()) if ia.size else 0


def pixel_differences(n: dict, px: dict) -> dict:
    """How one image (a `_record`) departs from its pixel pin: fractions, levels, depth steps."""
    both = n["px_mask"] & px["mask"]
    diff = np.abs(n["px_rgb8"].astype(np.int16) - px["rgb8"].astype(np.int16)).max(axis=-1)[both]
    return {"mask_pixels": float((n["px_mask"] != px["mask"]).mean()),
            "level_1_pixels": float((diff > 1).mean()) if diff.size else 0.0,
            "level_8_count": int((diff > 8).sum()),
            "level_max": int(diff.max()) if diff.size else 0,
            "depth_ulps": depth_ulps(n["px_depth"][both], px["depth"][both])}


def differences(now: dict, pinned: dict, pixels: dict, cpu: str) -> list[str]:
    """Every way `now` departs from the pins, one line each ([] when it matches)."""
    own = pinned.get(cpu)
    bad: list[str] = []
    if own is None and not pixels and not pinned:
        return [f"no pinned set for this CPU ({cpu}) and no pixel pin ({PIXELS.name}): nothing to compare with"]
    want_cases = set(own) if own is not None else {c for c in pixels if c != "cpu"} or set(next(iter(pinned.values())))
    if set(now) != want_cases:
        bad.append(f"cases differ: new {sorted(set(now) - want_cases)}, missing {sorted(want_cases - set(now))}")
    for case in sorted(want_cases & set(now)):
        n, px = now[case], pixels.get(case)
        if own is not None:
            w = own[case]
            if w["mask"] != n["mask"]:
                bad.append(f"{case}: mask changed")
            if w["depth"] != n["depth"]:
                if px is None:
                    bad.append(f"{case}: depth changed (no pixel pin to measure by how much)")
                elif (u := pixel_differences(n, px)["depth_ulps"]) > DEPTH_ULPS:
                    bad.append(f"{case}: depth moved by {u} float32 steps (> {DEPTH_ULPS})")
            d = float(np.abs(n["rgb_blocks"] - w["rgb_blocks"]).max())
            if d > RGB_TOL:
                bad.append(f"{case}: 8-bit image moved by {d:.4f} levels in a block")
            d = float(np.abs(n["normal_blocks"] - w["normal_blocks"]).max())
            if d > NORMAL_TOL:
                bad.append(f"{case}: normals moved by {d:.2e} in a block")
            continue
        if px is not None:
            got = pixel_differences(n, px)
            for k in ("mask_pixels", "level_1_pixels", "level_8_count"):
                if got[k] > OTHER_CPU[k]:
                    bad.append(f"{case}: {k} {got[k]:.4g} > {OTHER_CPU[k]:g} (largest difference "
                               f"{got['level_max']} levels)")
            if got["depth_ulps"] > DEPTH_ULPS:
                bad.append(f"{case}: depth moved by {got['depth_ulps']} float32 steps (> {DEPTH_ULPS})")
        # the normals (and, before a pixel pin exists, the colours) as block means against a pinned set
        w = next((c[case] for c in pinned.values() if case in c), None)
        if w is not None:
            for k in ("normal_blocks", "rgb_blocks") if px is None else ("normal_blocks",):
                d = float(np.abs(n[k] - w[k]).max())
                if d > OTHER_CPU[k]:
                    bad.append(f"{case}: {k} moved by {d:.2e} (> {OTHER_CPU[k]:g})")
        elif px is None:
            bad.append(f"{case}: in no pin")
    return bad


def test_images_unchanged(shared_meshes):
    pinned, pixels = _load(), _load_pixels()
    assert pixels, f"{PIXELS} is missing: the pins of every CPU but those in {DATA.name} (tools/pin_images.py)"
    cpu = _cpu()
    bad = differences(current(shared_meshes), pinned, pixels, cpu)
    how = "exact, this CPU's set" if cpu in pinned else f"within OTHER_CPU of {pixels['cpu']}'s pixels"
    assert not bad, f"{len(bad)} differences ({cpu}; {how}): {bad[:12]}"


def test_the_comparison_catches_a_wrong_span_and_a_moved_depth():
    """The checks can fail: a 7-pixel span 20 levels off, depth 20 steps off, one edge moved."""
    rng = np.random.default_rng(1)
    mask = np.zeros((64, 64), bool)
    mask[8:56, 8:56] = True
    rgb = rng.integers(0, 256, (64, 64, 3), dtype=np.uint8)
    depth = np.where(mask, rng.uniform(0.2, 0.9, (64, 64)), 1.0).astype(np.float32)
    px = {"rgb8": rgb, "mask": mask, "depth": depth}

    def rec(rgb=rgb, mask=mask, depth=depth) -> dict:
        return {"px_rgb8": rgb, "px_mask": mask, "px_depth": depth, "normal_blocks": np.zeros((GRID, GRID, 3))}

    pixels = {"cpu": "elsewhere", "s/m": px}
    assert differences({"s/m": rec()}, {}, pixels, "here") == []
    off = rgb.copy()
    off[30, 20:27] = (rgb[30, 20:27].astype(int) + 20) % 256  # a span of 7 pixels 20 levels off
    assert any("level_8_count 7" in b for b in differences({"s/m": rec(rgb=off)}, {}, pixels, "here"))
    deeper = depth.copy()
    deeper[mask] = np.nextafter(deeper[mask], np.float32(2))  # one step: within DEPTH_ULPS
    assert differences({"s/m": rec(depth=deeper)}, {}, pixels, "here") == []
    deeper[mask] = (deeper[mask].view(np.int32) + 20).view(np.float32)
    assert any("depth moved by 21" in b for b in differences({"s/m": rec(depth=deeper)}, {}, pixels, "here"))
    wider = mask.copy()
    wider[8:56, 56] = True  # an edge one pixel out: 48 of 4096 pixels
    assert any("mask_pixels" in b for b in differences({"s/m": rec(mask=wider)}, {}, pixels, "here"))
