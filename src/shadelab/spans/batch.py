"""A batch of spans and the scratch a method fills it with: the records every span kernel receives.

The rasterizer hands a method the spans of a row (the benchmark a block of spans, the operation counter
one span) as a `SpanBatch`: span s covers pixels xs[s] .. xs[s]+ns[s]-1 of row rows[s] of the G-buffer,
with attribute values A0[s] at its first pixel and DA[s] per pixel. `Scratch` is what a method may use
freely: `tmp` (C, 1, >= longest span + the registry's largest `scratch` + 2) and the per-span vectors a0, da.

`generic_batch(span, vectors)` is the batch loop of every method that has no loop of its own: its span
kernel is inlined into it, so one batch costs one call. With one vector (the normal alone) the loop has
no vector loop inside (measured on 6-pixel spans: binary:k=2 14.0 -> 10.5 ns/px against a vector loop of
one trip); with several, a span's vectors are filled one after the other inside the span loop, where
their independent work overlaps (vector by vector over the whole batch measured 5-20 % slower for N+L+V).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._jit import kernel


class SpanBatch(NamedTuple):
    count: int
    ns: np.ndarray    # (>= count,) int64 pixel counts
    xs: np.ndarray    # (>= count,) int64 first pixels
    rows: np.ndarray  # (>= count,) int64 G-buffer rows
    A0: np.ndarray    # (>= count, NA) float32 attributes at the first pixel
    DA: np.ndarray    # (>= count, NA) float32 increments per pixel


class Scratch(NamedTuple):
    tmp: np.ndarray   # (C, 1, L) float32: the method's own
    a0: np.ndarray    # (NA,) float32: one span's inputs, copied out of the batch
    da: np.ndarray


@kernel(inline="always")
def load_span(A0, DA, s, a0, da):
    """Span s's inputs into the per-thread vectors a0, da (a copy, not a view: no reference counting)."""
    for c in range(A0.shape[1]):
        a0[c] = A0[s, c]
        da[c] = DA[s, c]


def generic_batch(span, vectors: bool):
    """The batch loop `(b, nvec, out, scratch, params)` around the span kernel
    `span(n, a0, da, c, out, row, x0, tmp, params)` (see the module doc); `vectors`: the method fills
    nvec vectors (else one colour, c = 0). `spans.dispatch` inlines it into the method's own compiled
    loop: it is never cached on its own (one function object for every method would share one entry)."""

    # the bundles' arrays are taken out first: a field read inside the loop costs a reference count per access
    if vectors:
        def batch_loop(b, nvec, out, scratch, params):
            count, ns, xs, rows, A0, DA = b
            tmp, a0, da = scratch
            if nvec == 1:
                for s in range(count):
                    load_span(A0, DA, s, a0, da)
                    span(ns[s], a0, da, 0, out, rows[s], xs[s], tmp, params)
            else:
                for s in range(count):
                    load_span(A0, DA, s, a0, da)
                    for j in range(nvec):
                        span(ns[s], a0, da, 3 * j, out, rows[s], xs[s], tmp, params)
    else:
        def batch_loop(b, nvec, out, scratch, params):
            count, ns, xs, rows, A0, DA = b
            tmp, a0, da = scratch
            for s in range(count):
                load_span(A0, DA, s, a0, da)
                span(ns[s], a0, da, 0, out, rows[s], xs[s], tmp, params)
    return batch_loop
