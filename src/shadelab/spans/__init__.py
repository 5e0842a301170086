"""Span methods: how the unit vectors (or colours) of one scanline span are produced.

The rasterizer hands a method batches of spans (`spans.batch`); each method is one module here that
registers itself in `spans.registry`, and `spans.dispatch` routes to it. Importing this package imports
every method module, in the order `shadelab methods` lists them.
"""
from . import registry
from . import flat, gouraud, phong, phong_scalar, slerp, binary, equal_angle, truth  # noqa: F401,E401  (register)
from .registry import METHODS, Method, MethodSpec, parse_method, split_methods

__all__ = ["METHODS", "Method", "MethodSpec", "parse_method", "registry", "split_methods"]
