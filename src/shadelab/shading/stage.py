"""The shading stage, written once: fill a row's spans, normalise, light.

`shade_row` is what the band kernel runs for every row, what the benchmark's span-batch driver runs for
every block and what the operation counter runs for one span, so what is timed, what is counted and what
renders are the same code:

1. the method fills the batch of whole spans into row `row` of the G-buffer (`spans.dispatch.fill_spans`);
2. the partly hidden spans are filled whole into scratch and their visible runs copied in (`fill_partial`):
   methods always see a triangle's whole span (the paper's setting) and never a mask;
3. for a method of kind RAW the vectors of pixels xa..xb-1 are normalised (vectorised rsqrt);
4. unless the method writes colour, those pixels are lit into `scratch.acc`.

Methods may write up to OVERSHOOT pixels past a span's end (whole 8-lane chunks): spans are filled in x
order and the partly hidden runs copied after, so those pixels are written again or are not covered.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._jit import kernel
from ..spans.batch import Scratch, SpanBatch
from ..spans.dispatch import fill_spans, method_kind
from ..spans.registry import Kind
from .lighting import normalize_range, shade_range

OVERSHOOT = 8  # span methods may write this many pixels past a span's end (whole 8-lane chunks)
RAW, COLOR = int(Kind.RAW), int(Kind.COLOR)


class PartBatch(NamedTuple):
    """Partly hidden spans: `spans` fills them into scratch.part at xs (row 0); pixels run0..run1 of the
    G-buffer row are the visible run of each, whose span starts at G-buffer pixel runlo."""

    spans: SpanBatch
    run0: np.ndarray
    run1: np.ndarray
    runlo: np.ndarray


class StageScratch(NamedTuple):
    spans: Scratch       # the method's own scratch (tmp, a0, da)
    part: np.ndarray     # (C, 1, L) float32: where partly hidden spans are filled
    acc: np.ndarray      # (3, W) float32: lit colour of the row range
    work: np.ndarray     # (4, W) float32: the lighting's scratch


@kernel
def fill_partial(method, params, p, nvec, nout, g, row, scratch):
    """Fill the partly hidden spans of p into scratch.part, then copy each one's visible run into g."""
    if p.spans.count == 0:
        return
    part = scratch.part
    fill_spans(method, params, p.spans, nvec, part, scratch.spans)
    for s in range(p.spans.count):
        off = p.spans.xs[s] - p.runlo[s]
        for k in range(nout):
            for x in range(p.run0[s], p.run1[s] + 1):
                g[k, row, x] = part[k, 0, x + off]


@kernel
def shade_row(method, params, whole, p, g, row, xa, xb, light, scratch):
    """Steps 1-4 of the module doc for one row: `whole` (a SpanBatch) and `p` (a PartBatch) into row
    `row` of G-buffer `g`, then pixels xa..xb-1 normalised (RAW) and lit into scratch.acc (not COLOR)."""
    kind = method_kind(method)
    nout = 3 if kind == COLOR else 3 * light.nvec
    fill_spans(method, params, whole, light.nvec, g, scratch.spans)
    fill_partial(method, params, p, light.nvec, nout, g, row, scratch)
    if xb <= xa:
        return
    if kind == RAW:
        normalize_range(g, light.nvec, row, xa, xb)
    if kind != COLOR:
        shade_range(g, row, xa, xb, light, scratch.acc, scratch.work)


@kernel(inline="always")
def no_partial(batch):
    """An empty PartBatch shaped like `batch` (for drivers that have no hidden spans)."""
    empty = np.zeros(0, np.int64)
    return PartBatch(SpanBatch(0, batch.ns, batch.xs, batch.rows, batch.A0, batch.DA), empty, empty, empty)
