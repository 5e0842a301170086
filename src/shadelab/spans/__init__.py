"""Span methods: how the unit vectors (or colours) of one scanline span are produced.

The rasterizer hands a method one span: its pixel count `n`, the attribute values at its first pixel `a0`
and their per-pixel increments `da`; the method writes `out[c, row, x0 + i]` for i in 0..n-1.
"""
from .registry import METHODS, MethodInfo, MethodSpec, parse_method

__all__ = ["METHODS", "MethodInfo", "MethodSpec", "parse_method"]
