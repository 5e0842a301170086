"""Exact operation counts of the renderer's own span code, run uncompiled with a counting number type.

This module is the *child* side: `python -m shadelab.ops.counting` must run with `NUMBA_DISABLE_JIT=1` and
`SHADELAB_COUNTING=1` (set by `shadelab.ops.count_many`, which starts it). It reads a JSON list of jobs
`{"spec", "span", "vectors", "stages"?}` on stdin and writes a JSON list of results, one per job:
`{stage: {op: count}}` for the stages interpolate, normalize, shade (and "other" if anything ran outside a
staged kernel, which would be a bug).

Every float the kernels touch is a `Counted`: a float32 value whose arithmetic dunders, comparisons and
`__array_ufunc__` (np.sqrt, np.sin, ..., and numpy scalars operating on it) each add one to the counter of
the current stage. The G-buffer rows, the method's scratch and every float input (a0, da,
uniforms, light constants) are object-dtype arrays of `Counted`, so values stay counted through stores and
loads. The call is the one the band kernel makes for every row: `shading.stage.shade_row` (the method's
batch loop, the normalisation for RAW methods, the lighting).
"""
from __future__ import annotations

import json
import os
import sys
from collections import defaultdict

import numpy as np

#: counts[stage][op]
COUNTS: dict = defaultdict(lambda: defaultdict(int))
_STACK: list = []  # shadelab._jit.STAGE_STACK once imported (current stage = last entry)

_F32 = np.float32
_new = object.__new__

_UFUNC_OP = {
    np.add: "add", np.subtract: "add", np.multiply: "mul", np.true_divide: "div", np.divide: "div",
    np.sqrt: "sqrt", np.sin: "trig", np.cos: "trig", np.tan: "trig", np.arccos: "trig", np.arcsin: "trig",
    np.arctan: "trig", np.arctan2: "trig", np.power: "pow", np.exp: "trig", np.log: "trig",
    np.less: "cmp", np.less_equal: "cmp", np.greater: "cmp", np.greater_equal: "cmp", np.equal: "cmp",
    np.not_equal: "cmp", np.maximum: "cmp", np.minimum: "cmp", np.fmax: "cmp", np.fmin: "cmp",
    np.negative: "neg", np.absolute: "abs", np.hypot: "sqrt", np.reciprocal: "div",
    np.floor: "round", np.ceil: "round", np.rint: "round", np.square: "mul",
}


def _count(op: str) -> None:
    COUNTS[_STACK[-1] if _STACK else "other"][op] += 1


def _val(x):
    return x.v if isinstance(x, Counted) else x


def _wrap(r):
    if isinstance(r, (bool, np.bool_)):
        return bool(r)
    return Counted(r)


def _c(v):
    """A Counted holding v, which is already an np.float32 (no conversion)."""
    c = _new(Counted)
    c.v = v
    return c



class Counted:
    """A float32 that counts every operation done on it (see module doc)."""

    __slots__ = ("v",)

    def __init__(self, v):
        self.v = _F32(v)

    # arithmetic ------------------------------------------------------------------------------------
    def __add__(self, o):
        COUNTS[_STACK[-1] if _STACK else "other"]["add"] += 1
        return _c(self.v + (o.v if type(o) is Counted else _F32(o)))

    def __radd__(self, o):
        COUNTS[_STACK[-1] if _STACK else "other"]["add"] += 1
        return _c((o.v if type(o) is Counted else _F32(o)) + self.v)

    def __sub__(self, o):
        COUNTS[_STACK[-1] if _STACK else "other"]["add"] += 1
        return _c(self.v - (o.v if type(o) is Counted else _F32(o)))

    def __rsub__(self, o):
        COUNTS[_STACK[-1] if _STACK else "other"]["add"] += 1
        return _c((o.v if type(o) is Counted else _F32(o)) - self.v)

    def __mul__(self, o):
        COUNTS[_STACK[-1] if _STACK else "other"]["mul"] += 1
        return _c(self.v * (o.v if type(o) is Counted else _F32(o)))

    def __rmul__(self, o):
        COUNTS[_STACK[-1] if _STACK else "other"]["mul"] += 1
        return _c((o.v if type(o) is Counted else _F32(o)) * self.v)

    def __truediv__(self, o):
        COUNTS[_STACK[-1] if _STACK else "other"]["div"] += 1
        return _c(self.v / (o.v if type(o) is Counted else _F32(o)))

    def __rtruediv__(self, o):
        COUNTS[_STACK[-1] if _STACK else "other"]["div"] += 1
        return _c((o.v if type(o) is Counted else _F32(o)) / self.v)

    def __pow__(self, o):
        _count("pow")
        return Counted(self.v ** _F32(_val(o)))

    def __rpow__(self, o):
        _count("pow")
        return Counted(_F32(_val(o)) ** self.v)

    def __neg__(self):
        _count("neg")
        return Counted(-self.v)

    def __pos__(self):
        return self

    def __abs__(self):
        _count("abs")
        return Counted(abs(self.v))

    # comparisons -----------------------------------------------------------------------------------
    def _cmp(self, o, f):
        _count("cmp")
        return bool(f(self.v, _F32(_val(o))))

    def __lt__(self, o): return self._cmp(o, lambda a, b: a < b)
    def __le__(self, o): return self._cmp(o, lambda a, b: a <= b)
    def __gt__(self, o): return self._cmp(o, lambda a, b: a > b)
    def __ge__(self, o): return self._cmp(o, lambda a, b: a >= b)
    def __eq__(self, o): return self._cmp(o, lambda a, b: a == b)
    def __ne__(self, o): return self._cmp(o, lambda a, b: a != b)
    __hash__ = None

    def __bool__(self):
        _count("cmp")
        return bool(self.v != 0)

    # conversions: a value leaving the counted world is recorded, so a lost count cannot go unnoticed -
    def __float__(self):
        _count("escape")
        return float(self.v)

    def __int__(self):
        _count("escape")
        return int(self.v)

    def __repr__(self):
        return f"Counted({self.v!r})"

    # numpy -----------------------------------------------------------------------------------------
    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        if method != "__call__" or kwargs.get("out") is not None:
            return NotImplemented
        op = _UFUNC_OP.get(ufunc)
        if op is None:
            op = "other:" + ufunc.__name__
        _count(op)
        return _wrap(ufunc(*[_F32(_val(x)) for x in inputs]))


class CountedArray(np.ndarray):
    """Object-dtype array whose stores wrap plain numbers (module constants such as ZERO, ONE) as Counted,
    so that a constant stored by a kernel and read back is counted when used, as compiled code executes it."""

    def __setitem__(self, idx, value):
        if type(value) is not Counted and not isinstance(value, np.ndarray):
            value = Counted(value)
        super().__setitem__(idx, value)


def counted_array(a, shape=None) -> np.ndarray:
    """An object array (CountedArray) of Counted with a's values (or zeros of `shape`)."""
    if a is None:
        out = np.empty(shape, dtype=object)
        out.fill(UNWRITTEN)  # one shared zero: Counted values are never mutated in place
        return out.view(CountedArray)
    a = np.asarray(a, np.float32)
    out = np.empty(a.size, dtype=object)
    out[:] = [Counted(v) for v in a.reshape(-1)]
    return out.reshape(a.shape).view(CountedArray)


def plain(a: np.ndarray) -> np.ndarray:
    """float32 values of an object array of Counted (no counting)."""
    a = np.asarray(a)
    return np.array([c.v if isinstance(c, Counted) else np.float32(c) for c in a.reshape(-1)],
                    np.float32).reshape(a.shape)


# the pipeline, run through the shading stage -----------------------------------------------------------


def default_inputs(n: int, nvec: int, seed: int = 12345):
    """Span end vectors for counting: one span of `n` pixels from span_vectors (angles up to 20°). L and V
    get a positive z so the light is in front (N·L > 0 for most pixels: the specular branch runs)."""
    from ..workload import span_vectors

    a0, da = span_vectors(np.array([n]), nvec, seed=seed)
    return a0[0], da[0]


def _counted_lighting(light, conv):
    """The Lighting bundle with every float value counted (conv: counted_array or the float32 identity)."""
    scalar = Counted if conv is counted_array else np.float32
    return light._replace(lconst=conv(light.lconst), lcol=conv(light.lcol), vconst=conv(light.vconst),
                          ambient=conv(light.ambient), diffuse=conv(light.diffuse), ks=scalar(light.ks),
                          shininess=scalar(light.shininess))


def run_pipeline(spec, n, vectors="N", a0=None, da=None, stages=("interpolate", "normalize", "shade"),
                 counted=True, convert=True):
    """One span of n pixels through the shading stage (`shading.stage.shade_row`, what the band kernel runs
    for a row): fill, normalise (RAW methods), light (unless "shade" is not in `stages`).

    With counted=True, the inputs are Counted object arrays (the counting mode); with counted=False the
    same calls run on float32 arrays (compiled when JIT is on). Returns (g, acc) as float32 arrays."""
    from ..shading.lighting import lighting_for, normalize_range, standard_scene
    from ..shading.stage import OVERSHOOT, StageScratch, no_runs, shade_row, stage_scratch
    from ..spans.batch import Scratch, SpanBatch
    from ..spans.dispatch import fill_function
    from ..spans.registry import METHODS, Inputs, Kind, parse_method

    ms = parse_method(spec)
    light = lighting_for(standard_scene(vectors))
    nvec = light.nvec
    colour = ms.info.kind == Kind.COLOR  # gouraud, flat: the span's output is the final colour
    if a0 is None:
        if colour:
            # Gouraud gets colour x q and q; flat the face colour (its increments are unused)
            a0 = np.array([0.4, 0.5, 0.6, 1.0], np.float32)
            da = np.array([0.001, -0.002, 0.001, 0.0], np.float32)
        else:
            a0, da = default_inputs(n, nvec)
    C = 3 if colour else 3 * nvec
    if ms.info.inputs == Inputs.POSITION and len(a0) == C:  # truth: a point of the unit sphere, q = 1
        a0 = np.concatenate([a0, np.array([0.6, 0.0, 0.8, 1.0], np.float32)])
        da = np.concatenate([da, np.array([-0.001, 0.002, 0.0005, 0.0], np.float32)])
    conv = counted_array if counted else (lambda a, shape=None: np.zeros(shape, np.float32) if a is None
                                          else np.ascontiguousarray(a, np.float32))
    pad = max(4, C, len(a0))
    a0p = np.zeros((1, pad), np.float32)
    dap = np.zeros((1, pad), np.float32)
    a0p[0, :len(a0)] = a0
    dap[0, :len(da)] = da
    one = np.ones(1, np.int64)
    batch = SpanBatch(1, one * n, one * 0, one * 0, conv(a0p), conv(dap))
    g = conv(None, (C, 1, n + OVERSHOOT))  # methods may write OVERSHOOT pixels past the span
    # the stage's own scratch, its arrays made counted (or float32) by conv
    sized = stage_scratch(C, n, pad, n, max(m.scratch for m in METHODS.values()), False)
    scratch = StageScratch(Scratch(*(conv(None, a.shape) for a in sized.spans)), conv(None, sized.acc.shape),
                           conv(None, sized.work.shape), False)
    lit = "shade" in stages and not colour
    shade_row(fill_function(ms), int(ms.info.kind), ms.iparams, batch, no_runs(one), g, 0, 0, n if lit else 0,
              _counted_lighting(light, conv), scratch)
    if counted:
        missing = [i for i in range(n) if any(g[c, 0, i] is UNWRITTEN for c in range(C))]
        if missing:
            raise RuntimeError(f"{ms} wrote no value at {len(missing)} of {n} pixels (first {missing[0]}): "
                               "is it registered in spans.registry?")
    if not lit and not colour and "normalize" in stages and ms.info.kind == Kind.RAW:
        normalize_range(g, nvec, 0, 0, n)
    acc = scratch.acc if lit else None
    if counted and not convert:
        return None, None
    if counted:
        return plain(g), (plain(acc) if acc is not None else None)
    return g, acc


def count_job(job: dict) -> dict:
    COUNTS.clear()
    stages = tuple(job.get("stages") or ("interpolate", "normalize", "shade"))
    run_pipeline(job["spec"], int(job["span"]), job.get("vectors", "N"), stages=stages, convert=False)
    return {s: dict(ops) for s, ops in COUNTS.items()}


#: the shared zero that fresh arrays are filled with: a G-buffer pixel still holding it was never written
UNWRITTEN = Counted(0.0)


class _CountedFloat32(np.float32):
    """`np.float32` inside the kernel modules while counting: as a dtype it is float32 (so set-up code that
    builds float32 arrays is unchanged); called, `np.float32(v)` (a number made from an index or size,
    e.g. `ONE / np.float32(m)`) gives a Counted, so arithmetic between such numbers and module constants is
    counted too, as compiled code executes it. Outside a staged kernel it is numpy's."""

    def __new__(cls, v=0.0):
        if isinstance(v, np.ndarray):
            return v.astype(np.float32)
        if not _STACK:  # outside the kernels (set-up code such as shading.lighting_for): plain float32
            return np.float32(_val(v))
        return Counted(_val(v))


class _CountingNumpy:
    """Stands in for `numpy` inside the kernel modules while counting: numpy, with `_CountedFloat32`."""

    float32 = _CountedFloat32

    def __getattr__(self, name):
        return getattr(np, name)


def install_counting_numpy() -> None:
    """Import the kernel modules and give them the counting `np` (module-level constants stay float32)."""
    import importlib
    import pkgutil

    from .. import shading, spans

    proxy = _CountingNumpy()
    for pkg in (spans, shading):
        for info in pkgutil.iter_modules(pkg.__path__):
            mod = importlib.import_module(f"{pkg.__name__}.{info.name}")
            if getattr(mod, "np", None) is np and info.name != "registry":
                mod.np = proxy


def main() -> int:
    if os.environ.get("SHADELAB_COUNTING") != "1" or os.environ.get("NUMBA_DISABLE_JIT") != "1":
        print("shadelab.ops.counting: run with SHADELAB_COUNTING=1 NUMBA_DISABLE_JIT=1", file=sys.stderr)
        return 2
    from .. import _jit

    global _STACK
    _STACK = _jit.STAGE_STACK
    install_counting_numpy()
    np.seterr(all="ignore")  # as compiled code: inf/nan results, no warnings
    req = json.load(sys.stdin)
    out = []
    for job in req.get("jobs", []):
        try:
            out.append({"ok": True, "counts": count_job(job)})
        except Exception as exc:  # reported per job, the parent raises
            out.append({"ok": False, "error": f"{type(exc).__name__}: {exc}"})
    res = {"jobs": out}
    if req.get("compare"):
        res["compare"] = [_values(j) for j in req["compare"]]
    json.dump(res, sys.stdout)
    return 0


def _values(job):
    """Counted-mode outputs of one span (for comparison with the compiled run)."""
    a0 = np.asarray(job["a0"], np.float32)
    da = np.asarray(job["da"], np.float32)
    g, acc = run_pipeline(job["spec"], int(job["span"]), job.get("vectors", "N"), a0=a0, da=da)
    return {"g": g.tolist(), "acc": acc.tolist()}


if __name__ == "__main__":
    sys.exit(main())
