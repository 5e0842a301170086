"""`compare_methods`: render one scene with several span methods and measure each against a reference.

The result, a `Comparison`, holds the frames and the accuracy figures; `to_html(dir)` writes the PNGs,
heat maps, the grid, `metrics.json` and `index.html` (see `report.html`).
"""
from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ..errors import ShadelabError
from ..frame import Frame

#: What `shadelab compare` renders when `--methods` is not given (those not registered are skipped).
DEFAULT_METHODS = ("gouraud", "phong", "slerp", "binary:k=2", "binary:k=2,tail=exact", "equal-angle")

#: The accuracy fields every method's metrics carry (those of `shadelab.metrics.compare`).
ACCURACY_KEYS = ("angle_max_deg", "angle_mean_deg", "angle_p99_deg", "level_max", "level_mean", "psnr_db",
                 "frac_over_1", "pixels", "coverage_mismatch")

#: Operation counts per pixel are measured on one span of this many pixels, for these vector sets.
OPS_SPAN_PIXELS = 10
OPS_VECTORS = ("N", "NLV")

_RESERVED = {"grid", "index", "metrics"}


# --------------------------------------------------------------------------- method lists and names


def split_methods(text: str | Iterable[str]) -> list[str]:
    """Split `--methods` text into spec strings.

    Specs contain ',' themselves (`binary:k=2,tail=exact`), so a ',' only ends a spec where the next
    token starts a new one: a token whose name (before ':') is a registered method, or one that has no
    '=' at all (an unknown name, left for `parse_method` to report). `key=value` tokens continue the
    current spec. A ';' always separates.
    """
    from ..spans.registry import METHODS

    if not isinstance(text, str):
        out: list[str] = []
        for t in text:
            out += split_methods(t)
        return out
    if ";" in text:  # ';' always separates (as in `shadelab bench --methods`)
        return [s for part in text.split(";") for s in split_methods(part)]
    specs: list[str] = []
    for tok in (t.strip() for t in text.split(",")):
        if not tok:
            continue
        name = tok.partition(":")[0].strip()
        starts = name in METHODS or "=" not in tok or ("=" not in name and ":" in tok)
        if starts or not specs:
            specs.append(tok)
        else:
            specs[-1] += ("," if ":" in specs[-1] else ":") + tok
    return specs


def available_defaults() -> tuple[list[str], list[str]]:
    """(default methods registered now, default methods skipped because they are not registered)."""
    from ..spans.registry import METHODS

    have, skipped = [], []
    for s in DEFAULT_METHODS:
        (have if s.partition(":")[0] in METHODS else skipped).append(s)
    return have, skipped


def safe_name(spec: str, taken: set[str] | None = None) -> str:
    """A file-name stem for a spec: `binary:k=2,tail=exact` -> `binary_k-2_tail-exact`.

    Only [A-Za-z0-9._-] survive; ':' and ',' become '_', '=' becomes '-'. Names already in `taken` (and
    the page's own grid/index/metrics) get a numeric suffix; the chosen name is added to `taken`.
    """
    s = spec.strip().replace("=", "-")
    s = re.sub(r"[:,\s]+", "_", s)
    s = re.sub(r"[^A-Za-z0-9._-]+", "_", s)
    s = re.sub(r"_+", "_", s).strip("._-") or "method"
    s = s[:80]
    taken = set() if taken is None else taken
    base, n = s, 2
    while s.lower() in _RESERVED or s.lower() in {t.lower() for t in taken}:
        s = f"{base}-{n}"
        n += 1
    taken.add(s)
    return s


# --------------------------------------------------------------------------- per-pixel errors


def error_levels(frame: Frame, reference: Frame) -> np.ndarray:
    """(H, W) float32 colour error in 8-bit levels: max over channels of |rgb8 - rgb8_ref| (the images'
    8-bit rule, as `shadelab.metrics` measures level_max)."""
    _same_size(frame, reference)
    d = np.abs(frame.rgb8().astype(np.int16) - reference.rgb8().astype(np.int16))
    return d.max(axis=-1).astype(np.float32)


def has_normals(frame: Frame) -> bool:
    return frame.normal is not None and bool(np.any(frame.normal))


def angle_error_deg(frame: Frame, reference: Frame) -> np.ndarray | None:
    """(H, W) float32 angle between the two frames' normals in degrees, NaN where either has none;
    None when either frame carries no normals at all (e.g. Gouraud)."""
    _same_size(frame, reference)
    if not (has_normals(frame) and has_normals(reference)):
        return None
    a = frame.normal.astype(np.float64)
    b = reference.normal.astype(np.float64)
    ok = np.any(a != 0, axis=-1) & np.any(b != 0, axis=-1) & frame.mask & reference.mask
    # atan2(|a x b|, a . b): accurate for small angles, exactly 0 for identical normals
    ang = np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.einsum("hwc,hwc->hw", a, b)))
    return np.where(ok, ang, np.nan).astype(np.float32)


def _same_size(a: Frame, b: Frame) -> None:
    if a.color.shape != b.color.shape:
        raise ShadelabError(f"compare: frames differ in size: {a.width}x{a.height} vs {b.width}x{b.height}")


def _fallback_compare(frame: Frame, reference: Frame) -> dict:
    """The metrics of `shadelab.metrics.compare` (same definitions), used only when it is not installed."""
    both = frame.mask & reference.mask
    px = int(both.sum())
    a8, b8 = frame.rgb8().astype(np.int32), reference.rgb8().astype(np.int32)
    d = np.abs(a8 - b8)
    mse = float(np.mean(d.astype(np.float64) ** 2)) if d.size else 0.0
    out = {"angle_max_deg": None, "angle_mean_deg": None, "angle_p99_deg": None,
           "level_max": 0, "level_mean": 0.0, "frac_over_1": 0.0}
    if px:
        dc = d[both]
        out.update(level_max=int(dc.max()), level_mean=float(dc.mean()),
                   frac_over_1=float(np.mean(dc.max(axis=1) > 1)))
        ang = angle_error_deg(frame, reference)
        if ang is not None and np.isfinite(ang[both]).any():
            a = ang[both]
            a = a[np.isfinite(a)].astype(np.float64)
            out.update(angle_max_deg=float(a.max()), angle_mean_deg=float(a.mean()),
                       angle_p99_deg=float(np.percentile(a, 99)))
    out.update({
        "psnr_db": math.inf if mse == 0.0 else 10.0 * math.log10(255.0 ** 2 / mse),
        "pixels": px,
        "coverage_mismatch": int((frame.mask != reference.mask).sum()),
    })
    return out


def accuracy(frame: Frame, reference: Frame) -> tuple[dict, str]:
    """(metrics dict, where it came from): `shadelab.metrics.compare` when installed, else the fallback."""
    try:
        from ..metrics import compare
    except ImportError:
        return _fallback_compare(frame, reference), "shadelab.report fallback (shadelab.metrics not installed)"
    return dict(compare(frame, reference)), "shadelab.metrics.compare"


# --------------------------------------------------------------------------- operation counts


def ops_per_pixel(specs: list[str], span_pixels: int = OPS_SPAN_PIXELS,
                  vectors: tuple[str, ...] = OPS_VECTORS) -> tuple[dict, str]:
    """{spec: {vectors: {"total": float, "stages": {stage: {op: float}}}}} per pixel of one span, and a note.

    Uses `shadelab.ops` (`count_many` in one child process when present, else `count_ops`); returns
    ({}, why) when that package is not installed or counting fails.
    """
    try:
        from .. import ops as ops_mod
    except ImportError as exc:
        return {}, f"operation counts omitted: shadelab.ops is not installed ({exc})"
    count_many = getattr(ops_mod, "count_many", None)
    count_ops = getattr(ops_mod, "count_ops", None)
    if count_many is None and count_ops is None:
        return {}, "operation counts omitted: shadelab.ops has no count_ops/count_many"
    jobs = [(s, v) for s in specs for v in vectors]
    try:
        results = None
        if count_many is not None:
            results = _call_count_many(count_many, jobs, span_pixels)
        if results is None:
            results = [count_ops(s, span_pixels, vectors=v) for s, v in jobs]
    except Exception as exc:  # counting is a bonus: never lose the comparison over it
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return {}, f"operation counts omitted: counting failed ({first})"
    out: dict = {}
    for (s, v), res in zip(jobs, results):
        stages = {st: {op: c / span_pixels for op, c in ops.items()} for st, ops in dict(res).items()
                  if st != "total"}
        total = sum(c for ops in stages.values() for c in ops.values())
        out.setdefault(s, {})[v] = {"total": total, "stages": stages}
    return out, (f"operation counts per pixel of one {span_pixels}-pixel span (counted by shadelab.ops; "
                 f"N = normal only, NLV = normal, light and view vectors)")


def _call_count_many(count_many, jobs, span_pixels):
    """count_many([(spec, span_pixels, vectors), ...]); None when its signature does not fit."""
    try:
        res = count_many([(s, span_pixels, v) for s, v in jobs])
    except TypeError:
        return None
    res = list(res.values()) if isinstance(res, dict) else list(res)
    if len(res) != len(jobs):
        return None
    return res


# --------------------------------------------------------------------------- progress


class _Progress:
    """A rich progress bar on stderr while frames render; silent when stderr is not a terminal."""

    def __init__(self, total: int, enabled: bool | None):
        self._p = None
        if enabled is None:
            enabled = sys.stderr.isatty()
        if not enabled or total <= 0:
            return
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self._p = Progress(TextColumn("[bold]rendering[/] {task.description}"), BarColumn(),
                           MofNCompleteColumn(), TimeElapsedColumn(),
                           console=Console(stderr=True), transient=True)
        self._task = self._p.add_task("", total=total)

    def __enter__(self):
        if self._p is not None:
            self._p.start()
        return self

    def step(self, label: str | None = None, advance: int = 0):
        if self._p is not None:
            if label is not None:
                self._p.update(self._task, description=label)
            if advance:
                self._p.advance(self._task, advance)

    def __exit__(self, *exc):
        if self._p is not None:
            self._p.stop()


# --------------------------------------------------------------------------- the comparison


@dataclass
class Comparison:
    """Frames of one scene rendered by several methods, with accuracy against `reference`.

    frames:   {spec: Frame} in the order given (the reference is among them);
    metrics:  {spec: {accuracy keys..., "frame_seconds", "raster_shade_seconds", "canonical", "ops_per_pixel"?}};
    reference: the spec every frame is measured against;
    notes:    lines about what was skipped or omitted (shown on the page and in metrics.json).
    """

    frames: dict[str, Frame]
    metrics: dict[str, dict]
    reference: str
    scene: Any = None
    notes: list[str] = field(default_factory=list)
    ops_note: str | None = None
    metrics_source: str = ""
    backend: dict[str, dict] | None = None
    backend_frames: dict[str, Frame] = field(default_factory=dict)

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_frames(cls, frames: dict[str, Frame], reference: str, scene=None, notes=None) -> Comparison:
        """Measure already rendered frames against `frames[reference]`."""
        if reference not in frames:
            raise ShadelabError(f"compare: reference {reference!r} is not among the frames")
        ref = frames[reference]
        metrics, source = {}, ""
        for spec, fr in frames.items():
            m, source = accuracy(fr, ref)
            secs = fr.stats.get("seconds", {}) if fr.stats else {}
            m["frame_seconds"] = secs.get("total")
            m["raster_shade_seconds"] = secs.get("raster_shade")
            m["canonical"] = fr.method
            metrics[spec] = m
        return cls(frames=dict(frames), metrics=metrics, reference=reference, scene=scene,
                   notes=list(notes or []), metrics_source=source)

    # ------------------------------------------------------------------ per-pixel maps

    def error_map(self, spec: str) -> np.ndarray:
        """(H, W) colour error of `spec` against the reference in 8-bit levels."""
        return error_levels(self.frames[spec], self.frames[self.reference])

    def angle_map(self, spec: str) -> np.ndarray | None:
        """(H, W) normal angle error in degrees (NaN outside), None without normals."""
        return angle_error_deg(self.frames[spec], self.frames[self.reference])

    def file_names(self) -> dict[str, str]:
        """{spec: safe file stem}, stable for this comparison."""
        taken: set[str] = set()
        return {s: safe_name(s, taken) for s in self.frames}

    def grid_image(self):
        """The grid (PIL image): every method side by side, labelled, with enlarged crops below."""
        from .grid import make_grid

        return make_grid(self)

    # ------------------------------------------------------------------ extras

    def add_ops(self, span_pixels: int = OPS_SPAN_PIXELS) -> None:
        """Add operation counts per pixel (from shadelab.ops) to every method's metrics."""
        counts, note = ops_per_pixel([m.get("canonical") or s for s, m in self.metrics.items()], span_pixels)
        self.ops_note = note
        for s, m in self.metrics.items():
            c = counts.get(m.get("canonical") or s)
            if c is not None:
                m["ops_per_pixel"] = c

    def run_backend_check(self, methods=("phong", "gouraud"), mesh=None) -> dict:
        """Render `methods` with the OpenGL backend too and measure its agreement with the software frames.

        Raises ShadelabError with the backend's one-line reason when OpenGL is unavailable.
        """
        if self.scene is None:
            raise ShadelabError("backend check: this comparison has no scene to render")
        try:
            from .. import gl
        except ImportError as exc:
            raise ShadelabError(f"backend check: shadelab.gl is not installed ({exc})") from None
        ok, why = gl.available()
        if not ok:
            raise ShadelabError(f"backend check: OpenGL unavailable: {why}")

        self.backend = {}
        renderer = gl.GLRenderer(self.scene, mesh=mesh)
        try:
            for m in methods:
                sw = self._software_frame(m, mesh)
                glf = renderer.render(m)
                res = dict(gl.agreement(sw, glf))
                res["device"] = why
                self.backend[m] = res
                self.backend_frames[m] = glf
                self.backend_frames[f"software:{m}"] = sw
        finally:
            release = getattr(renderer, "release", None)
            if release is not None:
                release()
        return self.backend

    def _software_frame(self, method: str, mesh) -> Frame:
        from ..renderer import render
        from ..spans.registry import parse_method

        canon = str(parse_method(method))
        for fr in self.frames.values():
            if fr.method == canon:
                return fr
        return render(self.scene, canon, mesh=mesh)

    # ------------------------------------------------------------------ output

    def to_json(self) -> dict:
        """What metrics.json holds."""
        from .html import scene_summary

        return _jsonable({
            "reference": self.reference,
            "scene": scene_summary(self.scene, self.frames[self.reference]),
            "metrics_source": self.metrics_source,
            "ops_per_pixel_basis": self.ops_note,
            "notes": self.notes,
            "methods": self.metrics,
            "backend_check": self.backend,
        })

    def to_html(self, directory: str | Path = "shadelab-compare", bench: str | Path | None = None,
                bench_plot: str | Path | None = None) -> Path:
        """Write every PNG, metrics.json and index.html into `directory`; return the page's path."""
        from .html import write_report

        return write_report(self, Path(directory), bench=bench, bench_plot=bench_plot)

    def _repr_html_(self) -> str:
        from .html import notebook_html

        return notebook_html(self)

    def __repr__(self) -> str:
        return f"Comparison(reference={self.reference!r}, methods={list(self.frames)})"


def _jsonable(x):
    """Plain JSON: numpy scalars to Python, non-finite floats (PSNR of identical images) to null."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        x = float(x)
        return x if math.isfinite(x) else None
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, Path):
        return str(x)
    return x


def compare_methods(scene=None, methods: Iterable[str] | str | None = None, reference: str = "phong",
                    threads: int | None = None, *, mesh=None, ops: bool = True,
                    progress: bool | None = None) -> Comparison:
    """Render `scene` with every method in `methods` (spec strings, or one `--methods`-style string; None:
    the registered defaults) and measure each against `reference` (rendered too when not listed).

    The mesh is loaded once; a warm-up frame keeps JIT/cache loading out of the first method's time.
    `ops` adds operation counts per pixel when `shadelab.ops` is installed. `progress`: a rich bar on
    stderr (None: only when stderr is a terminal).
    """
    from ..mesh import load_mesh
    from ..renderer import _as_scene, render
    from ..spans.registry import parse_method

    notes: list[str] = []
    if methods is None:
        specs, skipped = available_defaults()
        if skipped:
            notes.append("skipped (not registered in this build): " + ", ".join(skipped))
    else:
        specs = split_methods(methods)
    if not specs:
        raise ShadelabError("compare: no methods to compare")
    parsed = [parse_method(s) for s in specs]
    ref_spec = parse_method(reference)
    sc = _as_scene(scene)
    if mesh is None:
        mesh = load_mesh(sc.mesh, sc.normals)

    # one entry per distinct method, keyed by the spec as the user wrote it
    order: list[tuple[str, Any]] = []
    seen: dict[str, str] = {}
    for text, p in zip(specs, parsed):
        canon = str(p)
        if canon in seen:
            notes.append(f"{text!s} is the same method as {seen[canon]!s}: rendered once")
            continue
        seen[canon] = text.strip()
        order.append((text.strip(), p))
    ref_key = seen.get(str(ref_spec))
    if ref_key is None:
        ref_key = reference.strip()
        order.insert(0, (ref_key, ref_spec))

    frames: dict[str, Frame] = {}
    with _Progress(len(order) + 1, progress) as bar:
        bar.step("warm-up")
        render(sc, order[0][1], threads=threads, mesh=mesh)  # JIT / cache load, not timed
        bar.step(advance=1)
        for text, p in order:
            bar.step(text)
            frames[text] = render(sc, p, threads=threads, mesh=mesh)
            bar.step(advance=1)
    cmp = Comparison.from_frames(frames, ref_key, scene=sc, notes=notes)
    if ops:
        cmp.add_ops()
    else:
        cmp.ops_note = "operation counts not requested"
    return cmp
