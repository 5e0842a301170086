"""Dispatch derived from the registry: each method's batch loop compiled on its own, as a function value.

The shading pass (`backends.software.band`) is compiled once for every method: it receives the method's
batch loop as a first-class function of one fixed signature, `FILL_SIGNATURE`
`(params, batch, nvec, out, scratch) -> None`, and calls it once per row. So a method used for the first
time compiles only its own loop (about a second), never the rasterizer or the lighting again.

`fill_function(spec)` gives that value for a parsed spec: a `FillFunction` (numba's
`WrapperAddressProtocol` around the loop's dispatcher, compiled eagerly with the signature and cached by
numba like any kernel), one per method and variant. A method's `Method.variant` picks, from its
parameters, which of its loops to compile (binary: auto, soa, k <= 2 or general), so one spec compiles
only the branch it runs. There is no list of methods in this file: a method that is registered is routed.

Uncompiled (NUMBA_DISABLE_JIT, the operation counter) `fill_function` returns the same loop as Python.
"""
from __future__ import annotations

import functools
import types as pytypes

import numba
import numpy as np

from .._jit import COUNTING, JIT_OPTIONS, FASTMATH
from .batch import Scratch, SpanBatch, generic_batch
from .registry import BY_ID, Inputs, MethodSpec, parse_method

_PYTHON = COUNTING or bool(numba.config.DISABLE_JIT)


def _example_types():
    i64 = np.zeros(1, np.int64)
    f2 = np.zeros((1, 1), np.float32)
    f1 = np.zeros(1, np.float32)
    f3 = np.zeros((1, 1, 1), np.float32)
    t = numba.typeof
    return (t(i64), t(SpanBatch(1, i64, i64, i64, f2, f2)), t(np.int64(1)), t(f3), t(Scratch(f3, f1, f1)))


#: the one signature of every method's batch loop as the shading pass calls it:
#: (params int64[:], SpanBatch, nvec int64, out float32[:, :, :] (C, rows, pixels), Scratch) -> None
FILL_SIGNATURE = None if _PYTHON else numba.types.none(*_example_types())


def _loop_template(params, b, nvec, out, scratch):
    BATCH(b, nvec, out, scratch, params)  # noqa: F821  (each loop's own global, see _loop_function)


def _loop_function(name: str, batch):
    """A module-level function of its own for one method's loop: the template's code with `BATCH` bound
    in its own globals, under a name of its own (numba's cache keys a kernel by its qualified name and
    code, not by its globals, so each loop needs its own name to get its own cache entry)."""
    g = dict(_loop_template.__globals__, BATCH=batch)
    fn = pytypes.FunctionType(_loop_template.__code__, g, name)
    fn.__qualname__ = name
    fn.__module__ = __name__
    return fn


def _batch_of(method, variant: str):
    """The Python batch loop `(b, nvec, out, scratch, params)` of a method's variant (the generic loop
    around its span kernel when it has no loop of its own), inlined into the loop function."""
    if method.variants:
        loop = method.variants[variant]
    elif method.batch is not None:
        loop = method.batch
    else:
        loop = generic_batch(method.span, method.inputs == Inputs.VECTORS)
    if _PYTHON or isinstance(loop, numba.core.dispatcher.Dispatcher):
        return loop
    # a plain Python loop (spans.batch.generic_batch's): inlined into the method's loop function
    return numba.njit(inline="always", error_model="numpy", fastmath=set(FASTMATH), nogil=True)(loop)


class FillFunction(numba.types.WrapperAddressProtocol):
    """A method's batch loop as a first-class function value of `FILL_SIGNATURE`: what the compiled
    shading pass receives (numba types it as `FunctionType(FILL_SIGNATURE)`, the same type for every
    method, so the pass is compiled once). Callable from Python too (the benchmark, the tests)."""

    def __init__(self, name: str, dispatcher):
        self.name = name
        self.dispatcher = dispatcher
        self._address = None

    def compile(self) -> "FillFunction":
        """Compile (or load from the cache) the loop for FILL_SIGNATURE."""
        self.dispatcher.compile(FILL_SIGNATURE.args)
        return self

    def __wrapper_address__(self) -> int:
        if self._address is None:
            from numba.experimental.function_type import _get_wrapper_address

            self.compile()
            self._address = _get_wrapper_address(self.dispatcher, FILL_SIGNATURE)
        return self._address

    def signature(self):
        return FILL_SIGNATURE

    def __call__(self, params, b, nvec, out, scratch):
        return self.dispatcher(params, b, nvec, out, scratch)

    def __repr__(self) -> str:
        return f"FillFunction({self.name})"


@functools.lru_cache(maxsize=None)
def _fill_for(mid: int, variant: str):
    m = BY_ID[mid]
    batch = _batch_of(m, variant)
    if _PYTHON:
        def loop(params, b, nvec, out, scratch):
            batch(b, nvec, out, scratch, params)
        return loop
    safe = "".join(ch if ch.isalnum() else "_" for ch in f"{m.name}_{variant}")
    name = f"fill_{safe}_{mid}"
    opts = dict(JIT_OPTIONS, fastmath=set(FASTMATH))
    return FillFunction(f"{m.name}:{variant}" if variant else m.name, numba.njit(**opts)(_loop_function(name, batch)))


def variant_of(spec: MethodSpec) -> str:
    """Which of the method's loops `spec` runs ("" for a method with one loop)."""
    m = spec.info
    return m.variant(spec.params) if m.variant is not None else ""


def fill_function(spec) -> FillFunction:
    """The batch loop of `spec` (a spec string or MethodSpec) as a function value (compiled on first use;
    as Python when the kernels run uncompiled)."""
    spec = parse_method(spec)
    return _fill_for(spec.info.id, variant_of(spec))


def fill_spans(spec, params, b, nvec, out, scratch):
    """Fill the spans of batch `b` (a SpanBatch) into `out` with `spec`'s loop, from Python (tests, the
    bound's checks): the same loop the shading pass calls."""
    fill_function(spec)(params, b, nvec, out, scratch)
