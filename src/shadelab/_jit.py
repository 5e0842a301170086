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

import atexit
import functools
import hashlib
import os
import shutil
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from .errors import CacheWarning

FASTMATH = frozenset({"nsz", "arcp", "contract", "afn", "reassoc"})
#: what every kernel (and every overload the kernels call) is compiled with
JIT_OPTIONS = {"cache": True, "error_model": "numpy", "fastmath": set(FASTMATH), "nogil": True}  # see CACHE

# LLVM's SLP (straight-line) vectoriser, off in numba by default: `spans.phong` writes 8-pixel chunks that
# only it turns into vector stores. numba reads this flag whenever it compiles, so it applies to every
# numba function compiled in this process after shadelab is imported (a speed setting, not a semantic one).
numba.config.SLP_VECTORIZE = 1
COUNTING = os.environ.get("SHADELAB_COUNTING") == "1"

# numba's SSA pass checks its own invariants on code it has inlined and warns ("variable ... is not in
# scope: please report") about the batch loops inlined into the kernels; the code is right (the pinned
# images and the counted kernels say so) and a user can do nothing about it, so it is not shown
from numba.core.errors import NumbaIRAssumptionWarning  # noqa: E402

warnings.filterwarnings("ignore", category=NumbaIRAssumptionWarning)


def _code_text(text: bytes) -> bytes:
    """What of a module's source can change a compiled kernel: its syntax tree without docstrings
    (comments are not in the tree), so editing a docstring or a comment does not recompile anything.
    A file that does not parse is hashed as it is."""
    import ast

    try:
        tree = ast.parse(text)
    except SyntaxError:
        return text
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) \
                and isinstance(getattr(body[0], "value", None), ast.Constant) and isinstance(body[0].value.value, str):
            node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree, include_attributes=False).encode()


def _source_digest() -> str:
    """Hash of the code (`_code_text`) of every shadelab module that defines kernels or constants they
    freeze (the method registry).

    numba's cache only checks the timestamp of a kernel's own file, so a kernel whose callee changed (a
    span method under the band kernel) would otherwise load stale code. Parsing every module costs ~0.3 s,
    so each file's code hash is remembered by the hash of its bytes (`<cache root>/code-hashes.json`)."""
    import json

    memo_path = Path(_cache_root()) / "code-hashes.json"
    try:
        memo = json.loads(memo_path.read_text())
    except (OSError, ValueError):
        memo = {}
    h = hashlib.sha1(numba.__version__.encode())
    root = Path(__file__).resolve().parent
    fresh = False
    for path in sorted(root.rglob("*.py")):
        text = path.read_bytes()
        if path.name in ("_jit.py", "registry.py") or b"_jit import" in text or b"import numba" in text:
            raw = hashlib.sha1(text).hexdigest()
            if raw not in memo:
                memo[raw] = hashlib.sha1(_code_text(text)).hexdigest()
                fresh = True
            h.update(str(path.relative_to(root)).encode())
            h.update(memo[raw].encode())
    if fresh:
        try:
            memo_path.parent.mkdir(parents=True, exist_ok=True)
            tmp = memo_path.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(json.dumps(memo))
            os.replace(tmp, memo_path)
        except OSError:  # an unwritable cache folder: parsed again next time
            pass
    return h.hexdigest()[:16]


def _cache_root() -> str:
    """The cache folder the user chose (or the default); the kernels go in a subfolder per source version."""
    return os.environ.get("SHADELAB_CACHE_DIR") or os.environ.get("NUMBA_CACHE_DIR") \
        or os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "shadelab")


def _cache_dir() -> str:
    return os.path.join(_cache_root(), "numba-" + _source_digest())


@dataclass(frozen=True)
class CacheState:
    """How this process caches its kernels, decided once at import (`open_cache`).

    mode "write": numba reads and writes `folder` itself; "read-only": `folder` cannot be written but
    holds kernels, so numba works in `dir`, a temporary folder of links to them (new kernels land there
    and go with the process); "memory": nothing is cached (`dir` None), every kernel compiles in memory.
    `why` says what is wrong with `root` in the last two modes."""

    mode: str
    root: str
    folder: str
    dir: str | None
    why: str = ""


def _unwritable(folder: str) -> str:
    """Why `folder` cannot hold numba's cache ("" when it can): numba checks this with a temporary file,
    and where its check fails it falls back to writing beside the sources (the package's __pycache__,
    validated only by timestamps), which is never wanted here."""
    p = Path(folder)
    for parent in (p, *p.parents):  # a regular file anywhere on the path
        if parent.exists() or parent.is_symlink():
            if not parent.is_dir():
                return "is a file, not a folder" if str(parent) in (folder, str(p.parent)) else \
                    f"{parent} is a file, not a folder"
            break
    try:
        os.makedirs(folder, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except OSError as e:
        return f"cannot be written ({e.strerror or e})"
    return ""


def _link_tree(src: str) -> str:
    """A temporary folder mirroring `src` with a symbolic link per file (numba reads through the links and
    replaces a link by a new file when it saves: `src` is never written); removed when the process exits."""
    dst = tempfile.mkdtemp(prefix="shadelab-cache-")
    atexit.register(shutil.rmtree, dst, True)
    for dirpath, _, files in os.walk(src):
        here = os.path.join(dst, os.path.relpath(dirpath, src))
        os.makedirs(here, exist_ok=True)
        for f in files:
            if os.path.getsize(os.path.join(dirpath, f)):
                os.symlink(os.path.join(dirpath, f), os.path.join(here, f))
            else:  # an empty marker (`compiling`): a file of its own, so touching it cannot reach `src`
                open(os.path.join(here, f), "wb").close()
    return dst


def open_cache(root: str | None = None) -> CacheState:
    """Decide how this process caches kernels (see `CacheState`); warn once (`CacheWarning`) when the
    folder is unusable or numba has to work on a read-only copy that cannot be made."""
    root = _cache_root() if root is None else root
    folder = os.path.join(root, "numba-" + _source_digest())
    why = _unwritable(folder)
    if not why:
        return CacheState("write", root, folder, folder)
    warm = os.path.isdir(folder) and any(f.endswith(".nbi") for _, _, fs in os.walk(folder) for f in fs)
    if warm:
        try:
            return CacheState("read-only", root, folder, _link_tree(folder), why)
        except OSError as e:
            why = f"{why}; it holds kernels, but no temporary folder for numba could be made ({e.strerror or e})"
    else:
        why += " and holds no kernels of this version" if os.path.isdir(folder) else ""
    warnings.warn(CacheWarning(f"kernel cache folder {root}: {why}: compiling in memory for this run, "
                               f"nothing is cached (point SHADELAB_CACHE_DIR at a writable folder)"),
                  stacklevel=2)
    return CacheState("memory", root, folder, None, why)


#: This process's kernel cache, per version of the whole source tree (see _source_digest).
CACHE = open_cache()
if CACHE.dir is not None:
    numba.config.CACHE_DIR = CACHE.dir
else:  # no cache at all: numba would otherwise write beside the sources
    JIT_OPTIONS["cache"] = False


#: float32 constants for kernels: numba promotes float32 op float64 to float64, so kernels use these.
ZERO = np.float32(0.0)
ONE = np.float32(1.0)
TWO = np.float32(2.0)
HALF = np.float32(0.5)

#: Stack of stage names while running in counting mode (innermost last).
STAGE_STACK: list[str] = []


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


#: the smallest first array argument (its length) for which a `SerialOrParallel` kernel runs its parallel build
PARALLEL_MIN = 65536


class SerialOrParallel:
    """A kernel with `prange` loops compiled twice from one source, each build on first use: serially
    (prange runs as range), or with `parallel=True` when numba's thread count is above 1 and the first
    array argument has at least PARALLEL_MIN elements.

    Why: a parallel build costs 10-20 s more to compile (numba's parfor passes, and its gufunc linked
    and optimised again), and on a small mesh the parallel regions cost more than they save (each wakes
    every thread: the default teapot's setup took 1.3 ms on one thread, 86-211 ms on two with a core
    busy), so a small scene's first image never pays for it. Called from Python only (the renderer's
    setup); `.serial` and `.parallel` are the two dispatchers."""

    def __init__(self, f, opts):
        self.py_func = f
        self._opts = opts
        self._serial = self._parallel = None
        functools.update_wrapper(self, f)

    @property
    def serial(self):
        if self._serial is None:
            self._serial = numba.njit(**self._opts)(self.py_func)
        return self._serial

    @property
    def parallel(self):
        if self._parallel is None:
            self._parallel = numba.njit(**dict(self._opts, parallel=True))(self.py_func)
        return self._parallel

    def __call__(self, *args):
        big = next((a.shape[0] >= PARALLEL_MIN for a in args if isinstance(a, np.ndarray) and a.ndim), False)
        return (self.parallel if big and numba.get_num_threads() > 1 else self.serial)(*args)


def kernel(fn=None, *, stage: str | None = None, parallel: bool = False, inline: str = "never"):
    """Compile `fn` with the project's numba settings; `stage` names its pipeline stage for op counting.
    `parallel`: a `SerialOrParallel` pair (for kernels called from Python)."""

    def deco(f):
        if COUNTING:
            return _staged(f, stage)
        opts = dict(JIT_OPTIONS, fastmath=set(FASTMATH))
        if inline != "never":
            opts["inline"] = inline
        if parallel:
            return SerialOrParallel(f, opts)
        return numba.njit(**opts)(f)

    return deco(fn) if fn is not None else deco


def next_item(counter):
    """counter[0] += 1 and the value before, atomically in compiled code: how the band workers take the
    next band (`raster.schedule`). As Python (NUMBA_DISABLE_JIT) a plain increment: one thread."""
    v = counter[0]
    counter[0] = v + 1
    return v


if not COUNTING and not numba.config.DISABLE_JIT:
    from llvmlite import ir as _llir
    from numba import types as _types
    from numba.core import cgutils as _cgutils
    from numba.extending import intrinsic as _intrinsic, overload as _overload

    @_intrinsic
    def _fetch_add(typingctx, counter):
        """counter[0] += 1, atomically (an int64 array's first element); the value before."""
        if not (isinstance(counter, _types.Array) and counter.dtype == _types.int64):
            return None

        def codegen(context, builder, sig, args):
            ary = context.make_array(sig.args[0])(context, builder, args[0])
            ptr = _cgutils.get_item_pointer(context, builder, sig.args[0], ary,
                                            [context.get_constant(_types.intp, 0)])
            return builder.atomic_rmw("add", ptr, _llir.Constant(_llir.IntType(64), 1), "monotonic")

        return _types.int64(counter), codegen

    @_overload(next_item, jit_options=dict(JIT_OPTIONS), inline="always")
    def _next_item_impl(counter):
        def impl(counter):
            return _fetch_add(counter)
        return impl
