"""Record the spans a real frame hands its span method: a method registered from outside the package whose
batch loop fills Phong (so the frame is a normal one) and copies every span it is handed (pixel count,
start values and per-pixel increments) into the parameter array the band kernel passes it.

The kernels pass a method's parameter array through untouched (`MethodSpec.iparams`), so a larger array,
given by a Method whose `encode` returns it, is the recording's buffer: int64 header [spans recorded,
capacity, planes], then one float32 record per span. Render with threads=1 (one writer).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from shadelab._jit import kernel
from shadelab.spans.counts import zero
from shadelab.spans.registry import BY_ID, METHODS, Inputs, Kind, Method, register
from shadelab.spans.scalar import normalize3

HEADER = 4  # int64 slots before the records (float32 index 2 * HEADER)
WIDTH = 25  # float32 per record: n, then A0 and DA of up to 12 planes


@kernel(inline="always")
def record_batch(b, nvec, out, scratch, params):
    count, ns, xs, rows, A0, DA = b
    rec = params.view(np.float32)
    C = 3 * nvec
    pos = params[0]
    for s in range(count):
        n = ns[s]
        for j in range(nvec):
            c = 3 * j
            for i in range(n):
                fi = np.float32(i)
                out[c, rows[s], xs[s] + i], out[c + 1, rows[s], xs[s] + i], out[c + 2, rows[s], xs[s] + i] = \
                    normalize3(A0[s, c] + fi * DA[s, c], A0[s, c + 1] + fi * DA[s, c + 1],
                               A0[s, c + 2] + fi * DA[s, c + 2])
        if pos < params[1]:
            base = 2 * HEADER + pos * WIDTH
            rec[base] = np.float32(n)
            for c in range(C):
                rec[base + 1 + c] = A0[s, c]
                rec[base + 13 + c] = DA[s, c]
            pos += 1
    params[0] = pos
    params[2] = C


@dataclasses.dataclass(frozen=True)
class _Recorder(Method):
    def encode(self, values: dict) -> np.ndarray:
        return BUFFER[0]


BUFFER = [np.zeros(HEADER, np.int64)]


def recorder() -> str:
    """Register the recording method (once) and return its name."""
    if "record-spans" not in METHODS:
        m = register(Method("record-spans", Kind.UNIT, Inputs.VECTORS, "Phong, recording its spans",
                            batch=record_batch, counts=lambda X, p: (zero(), zero())))
        r = _Recorder(**m.__dict__)
        METHODS[m.name] = r
        BY_ID[m.id] = r
    return "record-spans"


def record(renderer, scene=None, capacity: int = 4_000_000):
    """Render one frame with the recorder; returns (frame, ns (S,), A0 (S, C), DA (S, C)) of every span the
    band kernel handed the method, in the order it handed them."""
    buf = np.zeros(HEADER + (capacity * WIDTH + 1) // 2, np.int64)
    buf[1] = capacity
    BUFFER[0] = buf
    frame = renderer.render(recorder(), scene=scene)
    S, C = int(buf[0]), int(buf[2])
    if S >= capacity:
        raise RuntimeError(f"more than {capacity} spans: raise the capacity")
    rec = buf.view(np.float32)[2 * HEADER:2 * HEADER + S * WIDTH].reshape(S, WIDTH)
    return frame, rec[:, 0].astype(np.int64), rec[:, 1:1 + C].copy(), rec[:, 13:13 + C].copy()
