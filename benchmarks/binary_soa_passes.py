"""The passes of `binary:layout=soa` (spans/binary_soa.py) timed one by one on one chunk of its point table
(docs/design.md, binary): endpoints, their normalisation, the bisection levels, the copy to the pixels;
ns per table pixel (segments x 2^k).

    python benchmarks/binary_soa_passes.py [--spans 128] [--length 256] [--k 2]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from shadelab.spans import binary_soa as B
from shadelab.spans.binary import DEGEN_D1SQ, STABLE_D1SQ


def timed(f, *args, rep=200):
    f(*args)
    t0 = time.perf_counter()
    for _ in range(rep):
        r = f(*args)
    return (time.perf_counter() - t0) / rep, r


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spans", type=int, default=128)
    ap.add_argument("--length", type=int, default=256)
    ap.add_argument("--k", type=int, default=2)
    a = ap.parse_args()
    cnt, n, k = a.spans, a.length, a.k
    rng = np.random.default_rng(0)
    ns = np.full(cnt, n, np.int64)
    xs = np.zeros(cnt, np.int64)
    rows = np.arange(cnt, dtype=np.int64)
    A0 = rng.normal(size=(cnt, 3)).astype(np.float32)
    DA = (rng.normal(size=(cnt, 3)) * 0.003).astype(np.float32)
    out = np.zeros((3, cnt, n + 8), np.float32)
    tmp = np.zeros((3, 1, n + 4098), np.float32)  # what the band kernel gives a row of n pixels
    # the table's layout, as soa_batch lays it out
    S = 1 << k
    R = tmp.shape[2] // (2 * S)
    Px, Py, Pz = tmp[0, 0], tmp[1, 0], tmp[2, 0]
    D, Dinv, F = tmp[0, 0, S * R:], tmp[1, 0, S * R:], tmp[2, 0, S * R:]
    Z = tmp[1, 0, S * R:S * R + R]
    zero = np.float32(0)
    te, r = timed(B._endpoints, cnt, ns, A0, DA, 0, k, 0, 0, 0, zero, zero, zero, R, Px, Py, Pz)
    E = r[0]
    tn, _ = timed(B._normalize_ends, Px[:E], Py[:E], Pz[:E], Z, E)
    tl, _ = timed(B._levels, E - 1, k, False, R, Px, Py, Pz, D, Dinv, F, Z, STABLE_D1SQ, DEGEN_D1SQ)
    ts, _ = timed(B._scatter, cnt, ns, xs, rows, A0, DA, 0, out, k, 0, 0, 0, E, R, Px, Py, Pz, F)
    px = (E - 1) * S
    print(f"one chunk: {E - 1} segments of {S} px (spans of {n} px, k = {k}); ns per table pixel:")
    for name, v in (("endpoints", te), ("normalisation", tn), ("levels", tl), ("copy to pixels", ts)):
        print(f"  {name:15s} {v * 1e9 / px:6.2f}")


if __name__ == "__main__":
    main()
