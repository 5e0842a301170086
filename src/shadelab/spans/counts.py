"""Closed-form operation counts: the small algebra each method's `counts` function is written in.

A count is a dict {op: number} over OPS. The forms count what the kernels execute for one vector of one
span (stages interpolate and normalize); `shadelab.ops` multiplies by the vector count, adds the shading
stage, and the tests hold every form against the counted kernels for X = 1..300.
"""
from __future__ import annotations

#: Every operation counted, in the order tables show them (the one list: counts, the counter, the CLI).
OPS = ("add", "mul", "div", "sqrt", "trig", "pow", "cmp", "neg")
#: The arithmetic whose cost `shadelab.ops.opcost` measures and the claims price.
ARITHMETIC = OPS[:4]


def zero() -> dict:
    return {op: 0 for op in OPS}


def ops(**kw) -> dict:
    d = zero()
    d.update(kw)
    return d


def add(a: dict, b: dict, times: int = 1) -> dict:
    """a += times * b (in place), returned."""
    for op in OPS:
        a[op] += times * b[op]
    return a


NORMALIZE3 = ops(add=2, mul=3, div=3, sqrt=1, cmp=1)  # normalize3 of a non-zero vector
STEP3 = ops(add=3)                                      # N += D
SCALE3 = ops(mul=3)                                     # D = S dN
LERP3 = ops(add=3, mul=3)                               # a + i d, 3 components
