"""Closed forms of the exact operation counts, as functions of the span length X and the method's
parameters (see docs/ops.md). Each method's own form lives beside its kernel (`Method.counts` in its
`spans/` module); `tests/test_ops.py` holds every registered method's form against the counting run for
X in 1..300.

All interpolate/normalize counts are per vector and scale with nvec (1 for "N", 3 for "NLV"); the shade stage
does not depend on the method: per pixel 15 add, 25 mul, 1 div, 1 sqrt, 10 cmp (Blinn-Phong with one light,
H = normalize(L + V), integer shininess 32 by 5 squarings + 1 multiply, 3 colour channels). Colour methods
(gouraud, flat) have no shade stage per pixel: their lighting ran at the vertices or faces.
"""
from __future__ import annotations

from ..spans.counts import OPS, ops
from ..spans.registry import Kind, parse_method


def shade(X: int) -> dict:
    return ops(add=15 * X, mul=25 * X, div=X, sqrt=X, cmp=10 * X)


def closed_form(spec, X: int, vectors: str = "N") -> dict:
    """{stage: {op: count}} (interpolate, normalize, shade, total) predicted by the method's closed form."""
    ms = parse_method(spec)
    colour = ms.info.kind == Kind.COLOR
    nvec = 1 if vectors == "N" or colour else 3
    ip, nm = ms.info.counts(int(X), ms.params)
    out = {"interpolate": {k: v * nvec for k, v in ip.items()},
           "normalize": {k: v * nvec for k, v in nm.items()},
           "shade": ops() if colour else shade(int(X))}
    out["total"] = {op: sum(out[s][op] for s in ("interpolate", "normalize", "shade")) for op in OPS}
    return out
