"""Where binary:k=2's scalar time goes, by elimination (docs/design.md, "The lost third").

The method's batch loop and its span kernels against a stripped k = 2 kernel (no tail plan, no fallbacks,
no general path) and that kernel with each part added back, every variant in the same batch loop over the
benchmark's spans of seeded 100-pixel triangles (N only), interleaved over 9 rounds; ns per pixel, median.

    python benchmarks/binary_elimination.py
"""
import time

import numpy as np

from shadelab._jit import TWO, ZERO, kernel
from shadelab.spans import binary as BIN
from shadelab.spans.batch import Scratch, SpanBatch, load_span
from shadelab.spans.binary import STABLE_D1SQ, bisect_small, binary_batch, bisect_segment, fill_binary
from shadelab.spans.scalar import normalize3, span_vector, step3, store3
from shadelab.spans.segments import plan_segment as _plan_segment
from shadelab.spans.segments import scale3
from shadelab.bench.spanbatch import short_lengths
from shadelab.workload import span_vectors

@kernel(inline="always")
def stripped(n, a0, da, c, out, row, x0, tmp, params):
    rx, ry, rz, dx, dy, dz = span_vector(a0, da, c)
    ax, ay, az = normalize3(rx, ry, rz)
    store3(out, c, row, x0, ax, ay, az)
    Dx, Dy, Dz = scale3(dx, dy, dz, np.float32(4))
    x, y, z = rx, ry, rz
    last = n - 1
    L0 = 0
    while L0 < last:
        x, y, z = step3(x, y, z, Dx, Dy, Dz)
        bx, by, bz = normalize3(x, y, z)
        mlast = last - L0
        if mlast >= 4:
            mlast = 4
            store3(out, c, row, x0 + L0 + 4, bx, by, bz)
        cs = ax * bx + ay * by + az * bz
        d1sq = TWO + (cs + cs)
        bisect_small(out, c, row, x0 + L0, 2, mlast, ax, ay, az, bx, by, bz, d1sq, False)
        ax, ay, az = bx, by, bz
        L0 += 4

@kernel(inline="always")
def plan_only(n, a0, da, c, out, row, x0, tmp, params):
    """stripped + the fallback tests (zero ends, stability) but no tail plan / general path"""
    rx, ry, rz, dx, dy, dz = span_vector(a0, da, c)
    ax, ay, az = normalize3(rx, ry, rz)
    store3(out, c, row, x0, ax, ay, az)
    Dx, Dy, Dz = scale3(dx, dy, dz, np.float32(4))
    x, y, z = rx, ry, rz
    last = n - 1
    L0 = 0
    while L0 < last:
        x, y, z = step3(x, y, z, Dx, Dy, Dz)
        bx, by, bz = normalize3(x, y, z)
        mlast = last - L0
        if mlast >= 4:
            mlast = 4
            store3(out, c, row, x0 + L0 + 4, bx, by, bz)
        cs = ax * bx + ay * by + az * bz
        d1sq = TWO + (cs + cs)
        zero_end = (ax == ZERO and ay == ZERO and az == ZERO) or (bx == ZERO and by == ZERO and bz == ZERO)
        if d1sq < STABLE_D1SQ or zero_end:
            out[c, row, x0] = ZERO
        else:
            bisect_small(out, c, row, x0 + L0, 2, mlast, ax, ay, az, bx, by, bz, d1sq, False)
        ax, ay, az = bx, by, bz
        L0 += 4



@kernel(inline="always")
def with_plan(n, a0, da, c, out, row, x0, tmp, params):
    """+fallback tests + the tail plan (_plan_segment), no general path"""
    k, tail = params[0], params[1]
    S = 1 << k
    rx, ry, rz, dx, dy, dz = span_vector(a0, da, c)
    ax, ay, az = normalize3(rx, ry, rz)
    store3(out, c, row, x0, ax, ay, az)
    Dx, Dy, Dz = scale3(dx, dy, dz, np.float32(S))
    x, y, z = rx, ry, rz
    last = n - 1
    L0 = 0
    while L0 < last:
        kk, size, ex, ey, ez = _plan_segment(L0, last, S, k, tail, dx, dy, dz, Dx, Dy, Dz)
        x, y, z = step3(x, y, z, ex, ey, ez)
        bx, by, bz = normalize3(x, y, z)
        mlast = last - L0
        if mlast >= size:
            mlast = size
            store3(out, c, row, x0 + L0 + size, bx, by, bz)
        if kk > 0:
            cs = ax * bx + ay * by + az * bz
            d1sq = TWO + (cs + cs)
            zero_end = (ax == ZERO and ay == ZERO and az == ZERO) or (bx == ZERO and by == ZERO and bz == ZERO)
            if d1sq < STABLE_D1SQ or zero_end:
                out[c, row, x0] = ZERO
            else:
                bisect_small(out, c, row, x0 + L0, kk, mlast, ax, ay, az, bx, by, bz, d1sq, False)
        ax, ay, az = bx, by, bz
        L0 += size

@kernel(inline="always")
def with_general(n, a0, da, c, out, row, x0, tmp, params):
    """+fallback tests + the general path's call, no tail plan (k from params)"""
    k = params[0]
    S = 1 << k
    rx, ry, rz, dx, dy, dz = span_vector(a0, da, c)
    ax, ay, az = normalize3(rx, ry, rz)
    store3(out, c, row, x0, ax, ay, az)
    Dx, Dy, Dz = scale3(dx, dy, dz, np.float32(S))
    x, y, z = rx, ry, rz
    last = n - 1
    L0 = 0
    while L0 < last:
        x, y, z = step3(x, y, z, Dx, Dy, Dz)
        bx, by, bz = normalize3(x, y, z)
        mlast = last - L0
        if mlast >= S:
            mlast = S
            store3(out, c, row, x0 + L0 + S, bx, by, bz)
        cs = ax * bx + ay * by + az * bz
        d1sq = TWO + (cs + cs)
        zero_end = (ax == ZERO and ay == ZERO and az == ZERO) or (bx == ZERO and by == ZERO and bz == ZERO)
        fallback = d1sq < STABLE_D1SQ or zero_end
        if k <= 2 and not fallback:
            bisect_small(out, c, row, x0 + L0, k, mlast, ax, ay, az, bx, by, bz, d1sq, False)
        else:
            bisect_segment(out, c, row, x0, L0, k, mlast, ax, ay, az, bx, by, bz, d1sq, zero_end,
                           fallback, tmp, False, rx, ry, rz, dx, dy, dz)
        ax, ay, az = bx, by, bz
        L0 += S

def loop_of(span, with_tmp=True):
    """The batch loop of every variant: spans one after the other into row 0."""
    if with_tmp:
        @kernel
        def run(ns, xs, rows, A0, DA, out, tmp, a0, da, params):
            for s in range(ns.shape[0]):
                load_span(A0, DA, s, a0, da)
                span(ns[s], a0, da, 0, out, 0, xs[s], tmp, params)
    else:
        @kernel
        def run(ns, xs, rows, A0, DA, out, tmp, a0, da, params):
            for s in range(ns.shape[0]):
                load_span(A0, DA, s, a0, da)
                span(ns[s], a0, da, 0, out, 0, xs[s], params)
    return run


@kernel
def the_method(ns, xs, rows, A0, DA, out, tmp, a0, da, params):
    binary_batch(SpanBatch(ns.shape[0], ns, xs, rows, A0, DA), 1, out, Scratch(tmp, a0, da), params)


def main() -> None:
    ns = short_lengths(32768).astype(np.int64)
    xs = np.concatenate([[0], np.cumsum(ns + 8)[:-1]]).astype(np.int64)
    rows = np.zeros_like(ns)
    A0, DA = span_vectors(ns, 1, seed=3)
    A0, DA = np.ascontiguousarray(A0, np.float32), np.ascontiguousarray(DA, np.float32)
    out = np.zeros((3, 1, int(xs[-1] + ns[-1] + 16)), np.float32)
    tmp = np.zeros((3, 1, 8192), np.float32)
    a0, da = np.zeros(3, np.float32), np.zeros(3, np.float32)
    params = np.array([2, 0, 0, 0], np.int64)  # binary:k=2 (tail=extend, divisor=per-point, layout=scalar)
    runs = {"the method (binary_batch)": the_method,
            "fill_binary_small": loop_of(BIN.fill_binary_small, with_tmp=False),
            "fill_binary (general)": loop_of(fill_binary),
            "stripped": loop_of(stripped), "+ fallback tests": loop_of(plan_only),
            "+ tail plan": loop_of(with_plan), "+ general path": loop_of(with_general)}
    args = (ns, xs, rows, A0, DA, out, tmp, a0, da, params)
    for f in runs.values():
        f(*args)
    px = ns.sum()
    res = {k: [] for k in runs}
    for _ in range(9):
        for k, f in runs.items():
            t = time.perf_counter()
            for _ in range(20):
                f(*args)
            res[k].append((time.perf_counter() - t) / 20 / px * 1e9)
    print(f"{len(ns)} spans of {ns.mean():.2f} px on average (100-px triangles), N, k = 2")
    for k, v in res.items():
        print(f"{k:28s} {np.median(v):5.2f} ns/px")


if __name__ == "__main__":
    main()
