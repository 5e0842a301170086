"""One place for numba settings, so every kernel is compiled the same way and can also run uncompiled.

Settings that decided speed in the prototype (see docs/design.md): float32, `error_model='numpy'` (numba's
default inserts ZeroDivisionError checks that block vectorisation), fastmath without `nnan`/`ninf` (zero
vectors are handled by selects, not by NaN tricks), and `cache=True` so compile time is paid once.

Counting mode (`SHADELAB_COUNTING=1`, set by `shadelab.ops` in a subprocess together with
`NUMBA_DISABLE_JIT=1`) turns every `@kernel(stage=...)` function back into plain Python that records which
pipeline stage (interpolate, normalize, shade) is running, so a counting number type can attribute each
arithmetic operation of the *same source* to its stage.
"""
from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

import numba
import numpy as np

FASTMATH = frozenset({"nsz", "arcp", "contract", "afn", "reassoc"})
#: what every kernel (and every overload the kernels call) is compiled with
JIT_OPTIONS = {"cache": True, "error_model": "numpy", "fastmath": set(FASTMATH), "nogil": True}

# LLVM's SLP (straight-line) vectoriser, off in numba by default: `spans.phong` writes 8-pixel chunks that
# only it turns into vector stores. numba reads this flag whenever it compiles, so it applies to every
# numba function compiled in this process after shadelab is imported (a speed setting, not a semantic one).
numba.config.SLP_VECTORIZE = 1
COUNTING = os.environ.get("SHADELAB_COUNTING") == "1"

# numba's SSA pass checks its own invariants on code it has inlined and warns ("variable ... is not in
# scope: please report") about the batch loops inlined into the kernels; the code is right (the pinned
# images and the counted kernels say so) and a user can do nothing about it, so it is not shown
import warnings  # noqa: E402

from numba.core.errors import NumbaIRAssumptionWarning  # noqa: E402

warnings.filterwarnings("ignore", category=NumbaIRAssumptionWarning)


def _source_digest() -> str:
    """Hash of every shadelab module that defines kernels or constants they freeze (the method registry).

    numba's cache only checks the timestamp of a kernel's own file, so a kernel whose callee changed (a
    span method under the band kernel) would otherwise load stale code."""
    h = hashlib.sha1(numba.__version__.encode())
    root = Path(__file__).resolve().parent
    for path in sorted(root.rglob("*.py")):
        text = path.read_bytes()
        if path.name in ("_jit.py", "registry.py") or b"_jit import" in text or b"import numba" in text:
            h.update(str(path.relative_to(root)).encode())
            h.update(text)
    return h.hexdigest()[:16]


def _cache_dir() -> str:
    base = os.environ.get("SHADELAB_CACHE_DIR") or os.environ.get("NUMBA_CACHE_DIR") \
        or os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "shadelab")
    return os.path.join(base, "numba-" + _source_digest())


# Compiled kernels are cached per version of the whole source tree (see _source_digest).
numba.config.CACHE_DIR = _cache_dir()


#: float32 constants for kernels: numba promotes float32 op float64 to float64, so kernels use these.
ZERO = np.float32(0.0)
ONE = np.float32(1.0)
TWO = np.float32(2.0)
HALF = np.float32(0.5)

#: Stack of stage names while running in counting mode (innermost last).
STAGE_STACK: list[str] = []


class MethodTag(int):
    """A span method's kernel id, which numba types as its literal value (`types.IntegerLiteral`).

    The kernels that take one are compiled once per method, on first use, and only that method's code is
    compiled into them; numba's cache keeps each specialisation (numba.literally would recompile every
    time: its first, non-literal attempt is never cached)."""


def _register_method_tag() -> None:
    from numba import types
    from numba.extending import typeof_impl

    @typeof_impl.register(MethodTag)
    def _typeof_method_tag(val, c):
        return types.IntegerLiteral(int(val))


_register_method_tag()


def _staged(fn, stage):
    if stage is None:
        return fn

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        STAGE_STACK.append(stage)
        try:
            return fn(*args, **kwargs)
        finally:
            STAGE_STACK.pop()

    wrapper.stage = stage
    return wrapper


def kernel(fn=None, *, stage: str | None = None, parallel: bool = False, inline: str = "never"):
    """Compile `fn` with the project's numba settings; `stage` names its pipeline stage for op counting."""

    def deco(f):
        if COUNTING:
            return _staged(f, stage)
        opts = dict(JIT_OPTIONS, fastmath=set(FASTMATH))
        if parallel:
            opts["parallel"] = True
        if inline != "never":
            opts["inline"] = inline
        compiled = numba.njit(**opts)(f)
        return compiled

    return deco(fn) if fn is not None else deco
