"""The benchmark suites as groups of cases for `runner.measure_group`.

* normalization: span batches (seeded ~100-pixel triangles, and long spans of 64..512 px), small (in
  cache, ~32K px) and large (out of cache, ~4M px); per method and k: only the per-pixel unit vectors
  (N, and N+L+V), and the same with the lighting function. ns/pixel; ratios to phong-scalar and phong.
* frame: scenes x methods through `shadelab.render` (mesh loaded once per scene); ms/frame, fps, MPix/s,
  triangles/s and the stage split (setup, raster_shade).
* threads: the frame cases at 1..all cores; speed-up against 1 thread.
* peer: the same scenes drawn by the OpenGL backend (llvmpipe) and by shadelab's phong at the same thread
  count; frame-rate ratio and PSNR between the two images.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .runner import Case, Group, timed

SUITES = ("normalization", "frame", "threads", "peer")

#: The k values of the default normalization grid, per method (other parameters: every choice).
NORMALIZATION_K = {"binary": (1, 2, 3, 4, 5), "equal-angle": (0, 2, 5)}
BASELINES = ("phong-scalar", "phong")


# --------------------------------------------------------------------------- methods


def default_normalization_methods(quick: bool = False) -> list[str]:
    """phong-scalar, phong, then slerp / binary / equal-angle over their grids, for the methods
    registered in `shadelab.spans.METHODS` now (the others are skipped)."""
    from ..spans.registry import METHODS, Inputs, parse_method

    out = list(BASELINES)
    for name, info in METHODS.items():
        if name in BASELINES or info.inputs != Inputs.VECTORS:
            continue
        if quick:
            out.append(str(parse_method(name)))
            continue
        grid: list[dict] = [{}]
        for p in info.params:
            if p.only_with is not None:  # binary's budget: k=auto only, which the grid's k do not hold
                continue
            if p.kind == "int":
                vals = NORMALIZATION_K.get(name, (p.default,)) if p.name == "k" else (p.default,)
                vals = [v for v in vals if (p.lo is None or v >= p.lo) and (p.hi is None or v <= p.hi)]
            else:
                vals = list(p.choices)
            grid = [{**g, p.name: v} for g in grid for v in vals]
        for g in grid:
            spec = name + (":" + ",".join(f"{k}={v}" for k, v in g.items()) if g else "")
            out.append(str(parse_method(spec)))
    return out


def parse_methods(specs: list[str] | None, default: list[str], need_vectors: bool = False) -> list[str]:
    """Normalise user method specs (MethodSpecError on a bad one); None -> `default`."""
    from ..errors import MethodSpecError
    from ..spans.registry import Inputs, parse_method

    if not specs:
        return list(default)
    out = []
    for s in specs:
        spec = parse_method(s)
        if need_vectors and spec.info.inputs != Inputs.VECTORS:
            raise MethodSpecError(f"{spec}: the normalization suite needs a method that interpolates vectors")
        if str(spec) not in out:
            out.append(str(spec))
    return out


# --------------------------------------------------------------------------- normalization suite


@dataclass(frozen=True)
class BatchSpec:
    name: str      # short_small, long_big, ...
    spans: str     # "short" (100-px triangles) | "long" (64..512 px)
    pixels: int


def batch_specs(quick: bool) -> list[BatchSpec]:
    if quick:
        return [BatchSpec("short_small", "short", 4096), BatchSpec("long_small", "long", 4096)]
    return [BatchSpec("short_small", "short", 32768), BatchSpec("long_small", "long", 32768),
            BatchSpec("short_big", "short", 4 << 20), BatchSpec("long_big", "long", 4 << 20)]


_POOL: dict = {}


def _short_pool(triangles: int, seed: int):
    key = (triangles, seed)
    if key not in _POOL:
        from ..workload import triangle_spans

        _POOL[key] = triangle_spans(triangles, pixels=100, seed=seed)
    return _POOL[key]


def batch_lengths(b: BatchSpec, seed: int, pool_triangles: int = 2048) -> np.ndarray:
    """Span lengths of a batch, at least b.pixels pixels. Short spans: whole triangles from a pool of
    seeded 100-px triangles (rasterising millions in Python would take minutes), drawn in random order."""
    from .spanbatch import long_lengths

    if b.spans == "long":
        return long_lengths(b.pixels, seed=seed)
    lengths, tri = _short_pool(min(pool_triangles, max(8, b.pixels // 90)), seed)
    starts = np.searchsorted(tri, np.arange(tri.max() + 2))
    per_tri = [lengths[starts[i]:starts[i + 1]] for i in range(len(starts) - 1)]
    rng = np.random.default_rng(seed + 1)
    out, total = [], 0
    while total < b.pixels:
        for i in rng.permutation(len(per_tri)):
            out.append(per_tri[i])
            total += int(per_tri[i].sum())
            if total >= b.pixels:
                break
    return np.concatenate(out)


def span_batch_group(suite: str, name: str, batch, specs, shade: bool, min_sample_s: float,
                     baselines=BASELINES, case_meta: dict | None = None) -> Group:
    """The span methods `specs` (MethodSpecs) timed on `batch` (a `SeededSpans`), in ns per pixel: the one
    way span methods are timed, for the normalization suite and for `shadelab ops --paper` alike."""
    cases = []
    for spec in specs:
        label = str(spec)
        unit_err = batch.check(spec)
        cases.append(Case(
            key=f"{suite}/{batch.name}/nvec{batch.nvec}/{'shade' if shade else 'unit'}/{label}",
            label=label, fn=timed(lambda spec=spec, shade=shade, batch=batch: batch.run(spec, shade)),
            unit="ns/px", scale=1e9 / batch.pixels, min_sample_s=min_sample_s,
            meta={"method": label, "params": dict(spec.params), "batch": batch.name, **(case_meta or {}),
                  "nvec": batch.nvec, "vectors": "N" if batch.nvec == 1 else "N+L+V", "shade": shade,
                  "unit_error": unit_err, "valid": unit_err < 1e-2}))
    return Group(suite, name, cases, tuple(baselines), meta={"batch": batch.describe(), "shade": shade})


def time_span_methods(specs, lengths, nvec: int = 1, shade: bool = False, rounds: int = 7, min_s: float = 0.01,
                      seed: int = 0, inputs=None) -> dict:
    """Time the span methods `specs` (spec strings) on spans of `lengths` with `measure_group`, as the
    normalization suite does: {spec: {"ns_per_px": median, "rounds": [ns/px per round], "ratios":
    {baseline: {"median", "samples"}}}} per given spec, plus "pixels" and "spans". Ratios are the
    harness's, t(baseline) / t(spec) per round (> 1: the spec is faster), against phong-scalar and phong
    where they are among `specs`. `inputs`: (a0, da) of the spans (e.g. recorded from a frame) instead of
    the seeded vectors."""
    import random

    from ..spans.registry import parse_method
    from .runner import measure_group
    from .spanbatch import SeededSpans

    batch = SeededSpans("ops", np.asarray(lengths, np.int64), nvec, seed=seed)
    if inputs is not None:
        batch.a0, batch.da = (np.ascontiguousarray(x, np.float32).reshape(batch.a0.shape) for x in inputs)
    parsed = {s: parse_method(s) for s in specs}
    unique = list({str(p): p for p in parsed.values()}.values())
    group = span_batch_group("ops", "span methods", batch, unique, shade, min_s,
                             baselines=tuple(b for b in BASELINES if b in {str(p) for p in unique}))
    res = {r["label"]: r for r in measure_group(group, rounds, random.Random(seed))}
    out: dict = {s: {"ns_per_px": res[str(p)]["median"], "rounds": res[str(p)]["samples"],
                     "ratios": res[str(p)]["ratios"]} for s, p in parsed.items()}
    out["pixels"], out["spans"] = batch.pixels, batch.spans
    return out


def normalization_groups(methods: list[str], quick: bool, seed: int = 0):
    """Yields the groups lazily, so only one batch's arrays are alive at a time."""
    from ..spans.registry import parse_method
    from .spanbatch import SeededSpans

    specs = [parse_method(m) for m in methods]
    min_sample = 0.002 if quick else 0.015
    for b in batch_specs(quick):
        lengths = batch_lengths(b, seed)
        for nvec in (1, 3):
            batch = SeededSpans(b.name, lengths, nvec, seed=seed + nvec)
            for shade in (False, True):
                what = ("N" if nvec == 1 else "N+L+V") + (" +shade" if shade else "")
                yield span_batch_group("normalization", f"{b.name} {what}", batch, specs, shade, min_sample,
                                       case_meta={"spans": b.spans})
            del batch


# --------------------------------------------------------------------------- scenes


@dataclass(frozen=True)
class MeshScene:
    """A benchmark scene: a shared mesh framed from `view` (`scene.framing`), the camera moved to `zoom`
    times the framing distance; `two_lights` adds a second, dimmer point light; `shininess` overrides."""

    name: str
    rel: str          # the mesh file under the shared meshes
    width: int
    height: int
    view: tuple
    zoom: float = 1.0
    two_lights: bool = False
    shininess: float | None = None

    def scene_dict(self, path, bounds) -> dict:
        from ..scene.framing import framed_scene_dict

        d = framed_scene_dict(path, self.width, self.height, bounds, self.view)
        cam = d["camera"]
        eye, target = np.asarray(cam["eye"]), np.asarray(cam["target"])
        dist = float(np.linalg.norm(eye - target))
        if self.zoom != 1.0:
            cam["eye"] = (target + (eye - target) * self.zoom).tolist()
            cam["near"] = min(cam["near"], 0.18 * dist * self.zoom)
        if self.two_lights:
            d["lights"][0]["color"] = [0.9, 0.9, 0.9]
            d["lights"].append({"type": "point", "position": (target + np.array([3.0, 1.0, 2.0]) * 0.62 * dist)
                                .tolist(), "color": [0.4, 0.4, 0.5]})
        if self.shininess is not None:
            d["material"]["shininess"] = self.shininess
        return d


#: spot and armadillo face -z. teapot-fill is the pixel-bound frame: the archive teapot filling most of
#: 1600x1200 (686K shaded pixels), two point lights, a local viewer, shininess 90.
MESH_SCENES = (MeshScene("spot", "spot/spot_triangulated.obj", 512, 512, (0.6, 0.25, -1.0)),
               MeshScene("bunny", "bunny/bun_zipper.ply", 1024, 768, (0.0, 0.25, 1.0)),
               MeshScene("armadillo", "armadillo/Armadillo.ply", 1024, 1024, (0.0, 0.15, -1.0)),
               MeshScene("teapot-fill", "teapot/teapot.obj", 1600, 1200, (0.3, 0.35, 1.0), zoom=0.694,
                         two_lights=True, shininess=90.0))


def mesh_scene(name: str) -> MeshScene | None:
    return next((m for m in MESH_SCENES if m.name == name), None)


@dataclass
class BenchScene:
    name: str
    scene: object
    mesh: object

    @property
    def pixels(self) -> int:
        return self.scene.image.width * self.scene.image.height

    @property
    def size(self) -> str:
        return f"{self.scene.image.width}x{self.scene.image.height}"


def load_scenes(quick: bool, meshes: Path | None = None, names: list[str] | None = None) -> tuple[list, list]:
    """([BenchScene], [skipped reasons]). Quick: the built-in teapot at 128x128 only."""
    from ..mesh import load_mesh, load_mesh_file
    from ..paths import meshes_dir
    from ..scene import Scene, default_scene

    out, skipped = [], []
    if names is None or "teapot" in names:
        sc = default_scene().with_image_size(128, 128) if quick else default_scene()
        out.append(BenchScene("teapot", sc, load_mesh(sc.mesh, sc.normals)))
    if quick:
        return out, skipped
    folder = Path(meshes) if meshes is not None else meshes_dir()
    for ms in MESH_SCENES:
        if names is not None and ms.name not in names:
            continue
        path = folder / ms.rel
        if not path.is_file():
            skipped.append(f"{ms.name}: {path} not found")
            continue
        mesh = load_mesh_file(path, "auto")
        out.append(BenchScene(ms.name, Scene.from_dict(ms.scene_dict(path, mesh.bounds())), mesh))
    return out, skipped


def mesh_bytes(mesh) -> int:
    return int(sum(a.nbytes for a in (mesh.positions, mesh.normals, mesh.faces)))


def frame_bytes(frame) -> int:
    return int(sum(a.nbytes for a in (frame.color, frame.depth, frame.mask, frame.normal)))


# --------------------------------------------------------------------------- frame and threads suites


def _frame_case(bs: BenchScene, method: str, threads: int | None, key: str, label: str, meta: dict,
                outputs=None) -> Case:
    """Frames of one scene and method through a `Renderer` that keeps its buffers (as a viewer, an
    animation or `render --repeat` does); the frame time is the renderer's whole frame. Each round also
    records the frame's in-kernel stage times (`FrameStats.thread_seconds`, thread ms per frame) and the
    method's own ns per shaded pixel. `outputs`: what the frame writes (default: all, as compare asks)."""
    from ..clock import STAGES
    from ..renderer import Renderer

    r = Renderer(bs.scene, mesh=bs.mesh, threads=threads, reuse_visibility=False)  # whole frames
    state = {"frame": None}

    def run(reps: int):
        tot, setup, rs = 0.0, 0.0, 0.0
        stage = dict.fromkeys(("setup", *STAGES), 0.0)
        method_ns = []
        for _ in range(reps):
            f = state["frame"] = r.render(method, out=state["frame"], outputs=outputs)
            s = f.stats.seconds
            tot += s.total
            setup += s.setup
            rs += s.raster_shade
            ts = f.stats.thread_seconds
            if ts is not None:
                for k in stage:
                    stage[k] += getattr(ts, k)
                method_ns.append(f.stats.method_ns_per_px or 0.0)
        extras = {"setup_ms": setup / reps * 1e3, "raster_shade_ms": rs / reps * 1e3}
        if method_ns:
            extras.update({f"thread_{k}_ms": v / reps * 1e3 for k, v in stage.items()})
            extras["method_ns_per_px"] = sum(method_ns) / len(method_ns)
            extras["raster_ns_per_px"] = f.stats.raster_ns_per_px or 0.0
        return tot, extras

    return Case(key=key, label=label, fn=run, unit="ms/frame", scale=1e3,
                meta={"scene": bs.name, "size": bs.size, "pixels": bs.pixels, "triangles": int(bs.mesh.faces.shape[0]),
                      "method": method, "threads": threads, **meta})


def frame_groups(scenes: list[BenchScene], methods: list[str], threads: int | None):
    for bs in scenes:
        cases = [_frame_case(bs, m, threads, f"frame/{bs.name}/{m}", m, {}) for m in methods]
        yield Group("frame", f"{bs.name} {bs.size}", cases, BASELINES)


#: The frame's stages, measured inside the band kernel of every frame (`shadelab.clock`): the frame-stage
#: table is each method's in-frame thread time per stage, not a difference between frames.
STAGE_METHODS = ("flat", "gouraud", "phong", "phong-scalar")


def stage_groups(scenes: list[BenchScene], threads: int | None):
    for bs in scenes:
        cases = [_frame_case(bs, m, threads, f"stages/{bs.name}/{m}", m, {"stage_case": m}) for m in STAGE_METHODS]
        yield Group("stages", f"{bs.name} {bs.size}", cases, ("phong",))


def thread_counts(max_threads: int | None = None) -> list[int]:
    import numba

    top = numba.config.NUMBA_NUM_THREADS if max_threads is None else max_threads
    return list(range(1, top + 1))


def threads_groups(scenes: list[BenchScene], methods: list[str], counts: list[int]):
    for bs in scenes:
        for m in methods:
            cases = [_frame_case(bs, m, t, f"threads/{bs.name}/{m}/t{t}", f"t{t}", {"threads": t}) for t in counts]
            yield Group("threads", f"{bs.name} {bs.size} {m}", cases, ("t1",))


def finish_frame_results(results: list[dict]) -> None:
    """fps, MPix/s and triangles/s from each case's median ms/frame (and per round)."""
    for r in results:
        if r.get("unit") != "ms/frame":
            continue
        med = r["median"] / 1e3
        r["fps"] = 1.0 / med if med > 0 else None
        r["mpix_per_s"] = r["pixels"] / med / 1e6 if med > 0 else None
        if "triangles" in r:
            r["triangles_per_s"] = r["triangles"] / med if med > 0 else None


# --------------------------------------------------------------------------- peer suite


def gl_status(threads: int) -> tuple[bool, str]:
    """Is the OpenGL backend usable? Sets LP_NUM_THREADS first (llvmpipe reads it once, when the
    process's first GL context is created), unless the environment already sets it."""
    os.environ.setdefault("LP_NUM_THREADS", str(int(threads)))
    from ..backends.opengl import available

    return available()


#: The OpenGL frames the peer suite times, each against the shadelab frame with the same outputs:
#: (label, colour-only, colour dtype, shadelab outputs). A user who wants a picture draws colour only, so
#: that is the comparison for shadelab's image; with normals both write a float normal buffer too.
PEER_CONFIGS = (("image: opengl rgba8", True, "f1", ("color", "depth")),
                ("image: opengl rgba32f", True, "f4", ("color", "depth")),
                ("image+normals: opengl", False, "f4", None))


def peer_groups(scenes: list[BenchScene], threads: int, out_extra: list):
    """Per scene, two groups: the image alone (OpenGL colour-only into RGBA8 and into RGBA32F, each with a
    32-bit depth buffer, against shadelab writing no normals) and image + normals (OpenGL colour + normal
    RGBA32F attachments against shadelab writing its normal buffer). Appends {scene, psnr_db, ...} per
    scene to out_extra."""
    from ..backends.opengl import GLRenderer
    from ..metrics import image_diff
    from ..renderer import render

    for bs in scenes:
        g = GLRenderer(bs.mesh, threads=threads)
        f_gl = g.render(bs.scene, "phong")
        f_sl = render(bs.scene, "phong", threads=threads, mesh=bs.mesh)
        agree = image_diff(f_sl, f_gl)
        out_extra.append({"scene": bs.name, "size": bs.size, "gl_renderer": f_gl.stats.device,
                          "gl_threads": f_gl.stats.threads, "shadelab_threads": threads,
                          **{k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                             for k, v in agree.items()}})
        meta = {"scene": bs.name, "size": bs.size, "pixels": bs.pixels, "triangles": int(bs.mesh.faces.shape[0])}

        def gl_case(label, color_only, dtype):
            def run_gl(reps: int, g=g, scene=bs.scene):
                return float(sum(g.time_frames(scene, "phong", reps, color_only=color_only, color_dtype=dtype)))

            target = (f"colour {'RGBA8' if dtype == 'f1' else 'RGBA32F'} + depth32F" if color_only
                      else "colour RGBA32F + normal RGBA32F + depth32F")
            return Case(f"peer/{bs.name}/{label}", label, run_gl, "ms/frame", 1e3,
                        meta={**meta, "backend": "opengl", "method": "phong", "threads": f_gl.stats.threads,
                              "targets": target, "timing": "clear + draw + glFinish (upload and readback excluded)"})

        for part, configs in (("image", PEER_CONFIGS[:2]), ("image+normals", PEER_CONFIGS[2:])):
            outputs = configs[0][3]
            sl_label = f"{part}: shadelab"
            cases = [gl_case(lab, co, dt) for lab, co, dt, _ in configs]
            cases.append(_frame_case(bs, "phong", threads, f"peer/{bs.name}/{part}/shadelab", sl_label,
                                     {"backend": "shadelab", "peer_part": part,
                                      "outputs": sorted(outputs) if outputs else ["color", "depth", "normal"],
                                      "timing": "Renderer frame (buffers reused), setup included"},
                                     outputs=outputs))
            yield Group("peer", f"{bs.name} {bs.size} {part}", cases, tuple(c.label for c in cases[:-1]),
                        meta={"release": g.release if part == "image+normals" else (lambda: None)})


# --------------------------------------------------------------------------- memory probe


def memory_probe(mesh_path: Path, width: int, height: int, method: str = "phong", threads: int | None = None,
                 timeout: float = 600.0) -> dict:
    """Render one frame in a fresh process (so earlier suites don't inflate the peak) and report its
    peak RSS against the mesh's own arrays plus the frame buffers (see `shadelab.bench.memprobe`)."""
    cmd = [sys.executable, "-m", "shadelab.bench.memprobe", str(mesh_path), str(width), str(height), method]
    if threads is not None:
        cmd.append(str(threads))
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        return {"error": (p.stderr.strip().splitlines() or ["failed"])[-1]}
    return json.loads(p.stdout.strip().splitlines()[-1])
