"""Routes spans to their method's kernel by id: the only place that knows every method's signature.

The rasterizer and the benchmark hand methods spans in batches (a row's runs, a block of spans): one call
per batch picks the method, and that method's batch loop has its span kernel inlined. A span kernel fills
one vector (3 components from c) of one span. With one vector (the normal alone) the batch loop calls it
once per span with c = 0, a loop without a vector loop inside (measured on 6-pixel spans: binary:k=2 14.0
-> 10.5 ns/px against a vector loop of one trip); with several, the vectors of a span are filled one after
the other inside the span loop, where their independent work overlaps (vector by vector over the whole
batch measured 5-20 % slower for N+L+V). `phong` goes by one vector, or three, per pass over the batch
(spans.phong and the comments below say why). A call per span that passes arrays costs more than a short
span's work (measured on 6-pixel spans: `phong` 8.9 ns/px called per span against 2.5 inlined), and one
function with every method inlined took 245 s to compile; one small batch loop per method does neither.
"""
import numpy as np

from .._jit import kernel
from .binary import fill_binary
from .equal_angle import fill_equal_angle
from .gouraud import fill_flat, fill_gouraud
from .phong import LONG as PHONG_LONG
from .phong import fill_phong, fill_phong_long
from .phong_scalar import fill_phong_scalar
from .registry import BINARY, EQUAL_ANGLE, FLAT, GOURAUD, PHONG, PHONG_SCALAR, SLERP
from .slerp import fill_slerp


@kernel(inline="always")
def _load(A0, DA, s, a0, da):
    """Span s's inputs into the per-thread vectors a0, da (a copy, not a view: no reference counting)."""
    for c in range(A0.shape[1]):
        a0[c] = A0[s, c]
        da[c] = DA[s, c]


# One batch loop per method: see the module docstring for why.

@kernel
def _phong_spans(count, ns, xs, rows, A0, DA, nvec, out, j0):
    # vectors j0..nvec-1 one by one over the whole batch, so the span loop handles one vector (see spans.phong)
    for j in range(j0, nvec):
        for s in range(count):
            if ns[s] <= PHONG_LONG:
                fill_phong(ns[s], A0, DA, s, 3 * j, 3, out, rows[s], xs[s])
            else:
                fill_phong_long(ns[s], A0, DA, s, 3 * j, out, rows[s], xs[s])


@kernel
def _phong_spans_3(count, ns, xs, rows, A0, DA, nvec, out):
    # nvec >= 3: three vectors (9 components) per pass over the batch, then the rest one by one. A function
    # of its own: in `_phong_spans` the extra loop made the single-vector case 10 % slower
    j = 0
    while j + 3 <= nvec:
        for s in range(count):
            if ns[s] <= PHONG_LONG:
                fill_phong(ns[s], A0, DA, s, 3 * j, 9, out, rows[s], xs[s])
            else:
                for q in range(3):
                    fill_phong_long(ns[s], A0, DA, s, 3 * (j + q), out, rows[s], xs[s])
        j += 3
    if j < nvec:
        _phong_spans(count, ns, xs, rows, A0, DA, nvec, out, j)


@kernel
def _phong_scalar_spans(count, ns, xs, rows, A0, DA, nvec, out, a0, da):
    if nvec == 1:
        for s in range(count):
            _load(A0, DA, s, a0, da)
            fill_phong_scalar(ns[s], a0, da, 0, out, rows[s], xs[s])
    else:
        for s in range(count):
            _load(A0, DA, s, a0, da)
            for j in range(nvec):
                fill_phong_scalar(ns[s], a0, da, 3 * j, out, rows[s], xs[s])


@kernel
def _gouraud_spans(count, ns, xs, rows, A0, DA, out, a0, da):
    for s in range(count):
        _load(A0, DA, s, a0, da)
        fill_gouraud(ns[s], a0, da, out, rows[s], xs[s])


@kernel
def _flat_spans(count, ns, xs, rows, A0, DA, out, a0, da):
    for s in range(count):
        _load(A0, DA, s, a0, da)
        fill_flat(ns[s], a0, out, rows[s], xs[s])


@kernel
def _slerp_spans(count, ns, xs, rows, A0, DA, nvec, out, a0, da):
    if nvec == 1:
        for s in range(count):
            _load(A0, DA, s, a0, da)
            fill_slerp(ns[s], a0, da, 0, out, rows[s], xs[s])
    else:
        for s in range(count):
            _load(A0, DA, s, a0, da)
            for j in range(nvec):
                fill_slerp(ns[s], a0, da, 3 * j, out, rows[s], xs[s])


@kernel
def _binary_spans(count, ns, xs, rows, A0, DA, nvec, out, tmp, a0, da, k, tail, divisor):
    if nvec == 1:
        for s in range(count):
            _load(A0, DA, s, a0, da)
            fill_binary(ns[s], a0, da, 0, out, rows[s], xs[s], tmp, k, tail, divisor)
    else:
        for s in range(count):
            _load(A0, DA, s, a0, da)
            for j in range(nvec):
                fill_binary(ns[s], a0, da, 3 * j, out, rows[s], xs[s], tmp, k, tail, divisor)


@kernel
def _equal_angle_spans(count, ns, xs, rows, A0, DA, nvec, out, a0, da, k):
    if nvec == 1:
        for s in range(count):
            _load(A0, DA, s, a0, da)
            fill_equal_angle(ns[s], a0, da, 0, out, rows[s], xs[s], k)
    else:
        for s in range(count):
            _load(A0, DA, s, a0, da)
            for j in range(nvec):
                fill_equal_angle(ns[s], a0, da, 3 * j, out, rows[s], xs[s], k)


@kernel
def fill_spans(method_id, ip, count, ns, xs, rows, A0, DA, nvec, out, tmp, a0, da):
    """Fill spans 0..count-1: span s covers pixels xs[s]..xs[s]+ns[s]-1 of `out[:, rows[s]]`, with inputs
    A0[s], DA[s]. `ip`: the method's int parameters; `tmp`: scratch of shape (C, 1, >= n + 2**10 + 2) a
    method may use freely; a0, da: per-thread vectors of length >= A0.shape[1]."""
    if method_id == PHONG:
        if nvec >= 3:
            _phong_spans_3(count, ns, xs, rows, A0, DA, nvec, out)
        else:
            _phong_spans(count, ns, xs, rows, A0, DA, nvec, out, 0)
    elif method_id == PHONG_SCALAR:
        _phong_scalar_spans(count, ns, xs, rows, A0, DA, nvec, out, a0, da)
    elif method_id == GOURAUD:
        _gouraud_spans(count, ns, xs, rows, A0, DA, out, a0, da)
    elif method_id == FLAT:
        _flat_spans(count, ns, xs, rows, A0, DA, out, a0, da)
    elif method_id == SLERP:
        _slerp_spans(count, ns, xs, rows, A0, DA, nvec, out, a0, da)
    elif method_id == BINARY:
        _binary_spans(count, ns, xs, rows, A0, DA, nvec, out, tmp, a0, da, ip[0], ip[1], ip[2])
    elif method_id == EQUAL_ANGLE:
        _equal_angle_spans(count, ns, xs, rows, A0, DA, nvec, out, a0, da, ip[0])


def fill_span(method_id, ip, n, a0, da, nvec, out, row, x0, tmp):
    """One span (a batch of one): for tests and operation counting, which run it uncompiled too."""
    one = np.ones(1, np.int64)
    fill_spans(method_id, ip, 1, one * n, one * x0, one * row, a0.reshape(1, -1), da.reshape(1, -1), nvec,
               out, tmp, a0.copy(), da.copy())
