"""Dispatch derived from the registry: `fill_spans(method, ...)` runs the method's batch loop.

`method` is a `MethodTag` (shadelab._jit), which numba types as a literal: a kernel that takes one is
compiled once per method, with only that method's loop in it, and the loop is looked up here, in
`registry.BY_ID`, when numba compiles it (an `overload`). There is no list of methods in this file: a
method that is registered is routed. Uncompiled (NUMBA_DISABLE_JIT, the operation counter) the same
loops run as Python.

Also derived from the registry: `method_kind(method)` and `method_inputs(method)`, compile-time
constants in the kernels (inlined). `fill_spans` is a call: inlined into its callers (numba IR) the
generic loop around binary's span kernel did not compile ("unsupported op-code null()").
"""
from __future__ import annotations

import functools

from numba import types
from numba.core.errors import TypingError
from numba.extending import overload

from .._jit import JIT_OPTIONS
from .batch import generic_batch
from .registry import BY_ID, Inputs

_JIT = dict(JIT_OPTIONS)  # the overloads compile with the kernels' settings (fastmath above all)


@functools.lru_cache(maxsize=None)
def batch_loop(mid: int):
    """The Python function that fills a batch for method `mid`: its own loop, or the generic one."""
    m = BY_ID[mid]
    if m.batch is not None:
        loop = m.batch

        def own_loop(method, params, b, nvec, out, scratch):
            loop(b, nvec, out, scratch, params)
        return own_loop
    return generic_batch(m.span, m.inputs == Inputs.VECTORS)


def _literal_id(method) -> int:
    if not isinstance(method, types.IntegerLiteral):
        raise TypingError(f"span method: expected a MethodTag (a literal method id), got {method}")
    mid = method.literal_value
    if mid not in BY_ID:
        raise TypingError(f"span method: no method has id {mid}")
    return mid


def fill_spans(method, params, b, nvec, out, scratch):
    """Fill the spans of batch `b` (a SpanBatch) into `out` with method `method` (a MethodTag), using its
    parameters `params` (int64, see Method.encode) and `scratch` (a Scratch)."""
    batch_loop(int(method))(method, params, b, nvec, out, scratch)


@overload(fill_spans, jit_options=_JIT)
def _fill_spans(method, params, b, nvec, out, scratch):
    return batch_loop(_literal_id(method))


def _registry_constant(attr: str, doc: str):
    """A function `(method) -> int` giving the registered method's `attr`, and its overload: a
    compile-time constant in the kernels (inlined)."""

    def fn(method) -> int:
        return int(getattr(BY_ID[int(method)], attr))

    def _overload(method):
        value = int(getattr(BY_ID[_literal_id(method)], attr))

        def impl(method):
            return value
        return impl

    fn.__name__ = fn.__qualname__ = f"method_{attr}"
    fn.__doc__ = doc
    overload(fn, jit_options=_JIT, inline="always")(_overload)
    return fn


method_kind = _registry_constant("kind", "The method's Kind (what it writes into the G-buffer), as an int.")
method_inputs = _registry_constant("inputs", "The method's Inputs (what the rasterizer hands it per span), as an int.")
