"""The shading stage, written once: fill a row's spans, normalise, light.

`shade_row` is what the band kernel runs for every row, what the benchmark's span-batch driver runs for
every block and what the operation counter runs for one span, so what is timed, what is counted and what
renders are the same code:

1. the method fills the row's spans (its batch loop `fill`, a function value from `spans.dispatch`, one
   call per row): the spans wholly visible at
   their pixels of G-buffer row `row`, the partly hidden ones whole, past the row's end (the caller's
   choice of columns); methods always see a triangle's whole span (the paper's setting), never a mask;
2. the visible run of each partly hidden span is copied to its pixels (`copy_runs`);
3. for a method of kind RAW the vectors of pixels xa..xb-1 are normalised (vectorised rsqrt);
4. unless the method writes colour, those pixels are lit into `scratch.acc`.

With `scratch.timed`, each step reads the cycle counter (`shadelab.clock`) and `shade_row` returns the
ticks of fill, normalise and light: the method's own time inside a frame. (Returned, not written into a
bundle's array: numba 0.68 lost such writes in the band kernel, measured.)

Methods may write up to OVERSHOOT pixels past a span's end (whole 8-lane chunks): the visible spans are
filled in x order and the runs copied after, so those pixels are written again or are not covered; the
hidden spans lie OVERSHOOT apart.

Everything here is inlined into its callers: as calls, the bundles they pass cost reference counts on
every call (measured: about 1 ns/px on the benchmark's 2048-pixel blocks). The method's loop is the one
call per row; its kind (`Kind`, an int) is a run-time value, so this code is compiled once for every method.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._jit import kernel
from ..clock import ticks
from ..spans.batch import Scratch
from ..spans.registry import Kind
from .lighting import normalize_range, shade_range

OVERSHOOT = 8  # span methods may write this many pixels past a span's end (whole 8-lane chunks)
RAW, COLOR = int(Kind.RAW), int(Kind.COLOR)


class Runs(NamedTuple):
    """The visible runs of the row's partly hidden spans: run s is pixels run0[s]..run1[s], copied from
    the same planes at pixel + shift[s] (where its span was filled, past the row's end)."""

    count: int
    run0: np.ndarray
    run1: np.ndarray
    shift: np.ndarray


class StageScratch(NamedTuple):
    spans: Scratch       # the method's own scratch (tmp, a0, da)
    acc: np.ndarray      # (3, W) float32: lit colour of the row range
    work: np.ndarray     # (4, W) float32: the lighting's scratch
    timed: bool          # read the cycle counter around each step (`shadelab.clock`)


@kernel(inline="always")
def copy_runs(runs, nout, g, row):
    """Step 2: each visible run from where its span was filled to its pixels."""
    count, run0, run1, shift = runs
    for s in range(count):
        sh = shift[s]
        for k in range(nout):
            for x in range(run0[s], run1[s] + 1):
                g[k, row, x] = g[k, row, x + sh]


@kernel(inline="always")
def shade_row(fill, kind, params, spans, runs, g, row, xa, xb, light, scratch):
    """Steps 1-4 of the module doc for one row: the spans of `spans` (a SpanBatch) filled by `fill` (the
    method's batch loop, `spans.dispatch`) and the runs of `runs` copied, into row `row` of G-buffer `g`,
    then pixels xa..xb-1 normalised (kind RAW) and lit into scratch.acc (unless COLOR). Returns the ticks
    of (fill, normalise, light), zeros unless scratch.timed."""
    nvec = light.nvec
    nout = 3 if kind == COLOR else 3 * nvec
    timed = scratch.timed
    t0 = ticks() if timed else 0
    fill(params, spans, nvec, g, scratch.spans)
    copy_runs(runs, nout, g, row)
    t1 = ticks() if timed else 0
    t2 = t1
    t3 = t1
    if xb > xa:
        if kind == RAW:
            normalize_range(g, nvec, row, xa, xb)
            t2 = ticks() if timed else 0
        t3 = t2
        if kind != COLOR:
            shade_range(g, row, xa, xb, light, scratch.acc, scratch.work)
            t3 = ticks() if timed else 0
    return t1 - t0, t2 - t1, t3 - t2


@kernel
def stage_scratch(C, width, na, longest, pad, timed):
    """The shading stage's scratch for a G-buffer of C planes, rows of `width` pixels, spans of up to
    `longest` pixels with `na` inputs, and `pad` pixels a method may use past a span (the registry's
    largest `scratch`): the one place it is sized (band kernel, benchmark, operation counter)."""
    # np.empty: no method reads scratch it has not written (the operation counter checks), and zeroing it
    # cost ~3 ms per 1600x1200 frame (a band's scratch is ~200 KB)
    return StageScratch(Scratch(np.empty((C, 1, longest + pad + 2), np.float32), np.zeros(na, np.float32),
                                np.zeros(na, np.float32)),
                        np.empty((3, width), np.float32), np.empty((4, width), np.float32), timed)


@kernel(inline="always")
def no_runs(like):
    """An empty Runs (for drivers whose spans are all visible); `like`: an int64 array to type it by."""
    return Runs(0, like[:0], like[:0], like[:0])
