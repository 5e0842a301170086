"""Span methods: how the unit vectors (or colours) of one scanline span are produced.

The rasterizer hands a method batches of spans (`spans.batch`); each method is one module here that
registers itself in `spans.registry`, and `spans.dispatch` routes to it. The registry imports every method
module (`registry.METHOD_MODULES`, in the order `shadelab methods` lists them) the first time it is read.
"""
from . import registry
from .registry import METHODS, Method, MethodSpec, parse_method, split_methods

__all__ = ["METHODS", "Method", "MethodSpec", "parse_method", "registry", "split_methods"]
