"""The span methods, by name: the one list that dispatch, operation counting, the CLI and the docs read.

Each method is one module in `spans/` that ends with `register(Method(...))`: its name, what it writes
(`Kind`), what the rasterizer must hand it (`Inputs`), its parameters with their bounds, its batch loop
(the compiled function that fills a batch of spans) and its closed-form operation counts. `spans.dispatch`
derives the kernels' dispatch from this list (each method's loop compiled on its own, on first use, and
handed to the shading pass as a function value), so a method that is registered is routed, counted and
documented, and one that is not does not exist.

Spec strings: `NAME[:key=value,...]`, e.g. `binary:k=2,tail=exact`; `split_methods` splits a list of them.
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Callable

import numpy as np

from ..errors import MethodSpecError


class Kind(IntEnum):
    """What a method writes into the G-buffer for each pixel of its span."""

    RAW = 0    # unnormalised vectors: the shading stage normalises them (vectorised), then lights them
    UNIT = 1   # unit vectors: the shading stage lights them as they are
    COLOR = 2  # final RGB: written to the frame as is (clamped)


class Inputs(IntEnum):
    """What the rasterizer hands a method at the first pixel of each span (and per pixel in x)."""

    VECTORS = 0  # N, L per point light, V for a local viewer (x 1/w with perspective)
    VERTEX_COLOR = 1  # Gouraud vertex colour x q, and q (q = 1/w with perspective, 1 with affine)
    FACE = 2     # the face's flat colour (constant over the span)
    POSITION = 3  # VECTORS, then the model-space position x q and q (the analytic `truth` method)


#: Parameters the kernels receive per method, as int64 (ints as they are, choices as their index, a word
#: of an int parameter as its code, floats in units of `FLOAT_UNIT`).
MAX_PARAMS = 5
#: A float parameter reaches the kernels as round(value / FLOAT_UNIT) (int64): 1e-9 of its unit.
FLOAT_UNIT = 1e-9


@dataclass(frozen=True)
class Param:
    """One parameter of a method. kind "int" (lo..hi, and `words`: names the kernels receive as a code
    outside lo..hi, e.g. k=auto), "choice" or "float" (lo exclusive, hi inclusive). `only_with`
    (name, value): the parameter applies only when parameter `name` has that value; given otherwise it is
    refused (saying why), and it is None in the parsed parameters and left out of the spec string."""

    name: str
    default: object
    kind: str  # "int" | "choice" | "float"
    help: str
    lo: int | float | None = None
    hi: int | float | None = None
    choices: tuple[str, ...] = ()
    words: tuple[tuple[str, int], ...] = ()
    only_with: tuple[str, object] | None = None

    @property
    def values_text(self) -> str:
        """The allowed values as a user reads them: `1..10`, `1..10|auto`, `extend|exact` or `(0, 90]`."""
        if self.kind == "choice":
            return "|".join(self.choices)
        if self.kind == "float":
            return f"({self.lo:g}, {self.hi:g}]"
        return f"{self.lo}..{self.hi}" + "".join(f"|{w}" for w, _ in self.words)

    def code(self, value) -> int:
        """The value as the int64 the kernels read."""
        if value is None:
            return 0
        if self.kind == "choice":
            return self.choices.index(value)
        if self.kind == "float":
            return int(round(float(value) / FLOAT_UNIT))
        if isinstance(value, str):
            return dict(self.words)[value]
        return int(value)

    def parse(self, method: str, text: str):
        if self.kind == "float":
            try:
                v = float(text)
            except ValueError:
                raise MethodSpecError(f"{method}: {self.name} must be a number in {self.values_text}, "
                                      f"got {text!r}") from None
            if not (self.lo < v <= self.hi):  # NaN fails this too
                raise MethodSpecError(f"{method}: {self.name} must be a number in {self.values_text}, got {text}")
            return v
        if self.kind == "int":
            if text in dict(self.words):
                return text
            try:
                v = int(text)
            except ValueError:
                words = "".join(f" or {w}" for w, _ in self.words)
                raise MethodSpecError(f"{method}: {self.name} must be an integer{words}, got {text!r}") from None
            if (self.lo is not None and v < self.lo) or (self.hi is not None and v > self.hi):
                raise MethodSpecError(f"{method}: {self.name} must be in {self.lo}..{self.hi}, got {v}")
            return v
        if text not in self.choices:
            raise MethodSpecError(f"{method}: {self.name} must be one of {'|'.join(self.choices)}, got {text!r}")
        return text


@dataclass(frozen=True)
class Method:
    """One span method, as its module registers it.

    span:    the span kernel `(n, a0, da, c, out, row, x0, tmp, params)` that fills one vector (components
             c..c+2) of one span; `spans.batch.generic_batch` loops it over a batch (docs/span-interface.md);
    batch:   or a batch loop of the method's own, `(batch, nvec, out, scratch, params)` (phong has one);
    variants: or several batch loops by name, and `variant(values) -> name` choosing one from the parsed
             parameters, so a spec compiles only the loop its parameters select (binary: auto, soa, ...);
    counts:  closed-form operation counts `(X, params) -> (interpolate, normalize)` per vector of one span
             of X pixels (`spans.counts` helpers), checked against the counted kernels in the tests;
    scratch: extra pixels past a span's end the method may use in its scratch `tmp`, for its largest
             parameters (the kernels size `tmp` from the largest over the registry);
    scene_params: for a method whose kernels need values of the scene (truth: the analytic surface),
             `(scene, values) -> int64 kernel parameters`; scene None gives the values the kernels run
             with where there is no scene (operation counts); SceneError where a scene cannot have them;
    id:      the method's number in the kernels (set by `register`).
    """

    name: str
    kind: Kind
    inputs: Inputs
    summary: str
    params: tuple[Param, ...] = ()
    span: Callable | None = field(default=None, compare=False, repr=False)
    batch: Callable | None = field(default=None, compare=False, repr=False)
    variants: dict | None = field(default=None, compare=False, repr=False)
    variant: Callable | None = field(default=None, compare=False, repr=False)
    counts: Callable | None = field(default=None, compare=False, repr=False)
    scratch: int = 0
    scene_params: Callable | None = field(default=None, compare=False, repr=False)
    id: int = -1

    def encode(self, values: dict) -> np.ndarray:
        """Parameters as the int64 array the kernels read (ints as is, choices as their index)."""
        out = [p.code(values[p.name]) for p in self.params]
        return np.asarray(out + [0] * (MAX_PARAMS - len(out)), dtype=np.int64)


@dataclass(frozen=True)
class MethodSpec:
    """A parsed spec string: the method and its full parameter set (defaults filled in)."""

    info: Method
    params: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.info.name

    @property
    def iparams(self) -> np.ndarray:
        if self.info.scene_params is not None:
            return self.info.scene_params(None, self.params)
        return self.info.encode(self.params)

    def params_for(self, scene) -> np.ndarray:
        """The kernels' parameters for rendering `scene` (SceneError where the method cannot draw it)."""
        if self.info.scene_params is not None:
            return self.info.scene_params(scene, self.params)
        return self.iparams

    def __str__(self) -> str:
        if not self.info.params:
            return self.info.name
        return self.info.name + ":" + ",".join(f"{p.name}={self.params[p.name]!r}" if p.kind == "float" else
                                               f"{p.name}={self.params[p.name]}"
                                               for p in self.info.params if self.params[p.name] is not None)


def slots(params: tuple[Param, ...], *names: str) -> tuple[int, ...]:
    """The positions of the named parameters in a method's declaration: the kernels read `params[K_AT]`,
    never a number written by hand, so reordering a declaration cannot change what they do."""
    index = {p.name: i for i, p in enumerate(params)}
    missing = [n for n in names if n not in index]
    if missing:
        raise MethodSpecError(f"no parameter {', '.join(missing)} in the declaration ({', '.join(index)})")
    return tuple(index[n] for n in names)


#: The methods `shadelab compare`, `shadelab ops` and the frame benchmarks use when none are given.
DEFAULT_METHODS = ("gouraud", "phong", "phong-scalar", "slerp", "binary:k=2", "binary:k=2,tail=exact",
                   "equal-angle")

#: The package's method modules (in `spans/`), in the order `shadelab methods` lists them; a method's kernel
#: id is its module's place here.
METHOD_MODULES = ("flat", "gouraud", "phong", "phong_scalar", "slerp", "binary", "equal_angle", "truth")


class _Registry(dict):
    """A dict that imports the package's method modules the first time it is read, so that what only needs
    the registry's grammar (`shadelab --help`, spec parsing errors) does not import numba and compile
    nothing."""

    loaded = False

    @classmethod
    def load(cls) -> None:
        if not cls.loaded:
            cls.loaded = True
            import importlib

            for name in METHOD_MODULES:
                importlib.import_module(f"{__package__}.{name}")

    def __getitem__(self, key):
        self.load()
        return dict.__getitem__(self, key)

    def __contains__(self, key):
        self.load()
        return dict.__contains__(self, key)

    def __iter__(self):
        self.load()
        return dict.__iter__(self)

    def __len__(self):
        self.load()
        return dict.__len__(self)

    def get(self, key, default=None):
        self.load()
        return dict.get(self, key, default)

    def keys(self):
        self.load()
        return dict.keys(self)

    def values(self):
        self.load()
        return dict.values(self)

    def items(self):
        self.load()
        return dict.items(self)


#: name -> Method, in registration order (the order of `shadelab methods`).
METHODS: dict[str, Method] = _Registry()
#: kernel id -> Method.
BY_ID: dict[int, Method] = _Registry()


def register(method: Method) -> Method:
    """Add a method to the registry and return it with its kernel id set.

    Methods of this package are numbered by their module's place in METHOD_MODULES. A method registered
    from elsewhere (a user's module, a test) gets an id derived from its batch loop's source, so a
    compiled loop cached for one version of it is never taken for another."""
    _Registry.load()
    if dict.__contains__(METHODS, method.name):
        raise MethodSpecError(f"method {method.name!r} is already registered")
    if len(method.params) > MAX_PARAMS:
        raise MethodSpecError(f"method {method.name!r}: at most {MAX_PARAMS} parameters")
    if sum(x is not None for x in (method.span, method.batch, method.variants)) != 1 \
            or (method.variants is None) != (method.variant is None):
        raise MethodSpecError(f"method {method.name!r}: give a span kernel, a batch loop, or variants with "
                              f"their chooser (one of them)")
    fn = method.batch if method.batch is not None else method.span
    if fn is None:  # variants: the chooser is the method module's own function
        fn = method.variant
    module = getattr(fn, "__module__", "") or ""
    package, _, base = module.rpartition(".")
    if package == __package__ and base in METHOD_MODULES:
        mid = METHOD_MODULES.index(base)
    else:
        import inspect

        try:
            src = inspect.getsource(getattr(fn, "py_func", fn))
        except (OSError, TypeError):
            src = method.name
        mid = 1000 + zlib.crc32(f"{method.name}\n{src}".encode()) % 1_000_000
    m = Method(**{**method.__dict__, "id": mid})
    dict.__setitem__(METHODS, m.name, m)
    dict.__setitem__(BY_ID, mid, m)
    return m


def unregister(name: str) -> None:
    """Remove a method registered from outside the package (for tests and experiments)."""
    _Registry.load()
    m = METHODS.pop(name)
    BY_ID.pop(m.id, None)


def parse_method(spec: "str | MethodSpec") -> MethodSpec:
    """Parse `NAME[:key=value,...]`; unknown names or keys, repeated keys and bad values raise
    MethodSpecError."""
    if isinstance(spec, MethodSpec):
        return spec
    if not isinstance(spec, str) or not spec.strip():
        raise MethodSpecError(f"method: expected a spec string like 'binary:k=2', got {spec!r}")
    name, _, rest = spec.strip().partition(":")
    name = name.strip()
    if name not in METHODS:
        raise MethodSpecError(f"method: unknown method {name!r}; known: {', '.join(METHODS)}")
    info = METHODS[name]
    values = {p.name: p.default for p in info.params}
    by_name = {p.name: p for p in info.params}
    seen: set[str] = set()
    if rest.strip():
        for item in rest.split(","):
            key, eq, val = item.partition("=")
            key, val = key.strip(), val.strip()
            if not eq or not key:
                raise MethodSpecError(f"{name}: expected key=value, got {item.strip()!r}")
            if key not in by_name:
                known = ", ".join(by_name) or "none"
                raise MethodSpecError(f"{name}: unknown parameter {key!r} (parameters: {known})")
            if key in seen:
                raise MethodSpecError(f"{name}: parameter {key!r} given twice in {spec.strip()!r}")
            seen.add(key)
            values[key] = by_name[key].parse(name, val)
    for p in info.params:
        if p.only_with is None or values[p.only_with[0]] == p.only_with[1]:
            continue
        if p.name in seen:
            on, ov = p.only_with
            raise MethodSpecError(f"{name}: {p.name} applies only with {on}={ov}; with {on}={values[on]} it has "
                                  f"no effect, so it is refused")
        values[p.name] = None
    return MethodSpec(info, values)


#: The method-list grammar, as `--help` and the README state it.
METHOD_LIST_HELP = ("method specs separated by ',' or ';': a ',' followed by key=value continues the "
                    "method before it (binary:k=2,tail=exact is one method; binary,tail=exact is "
                    "binary:tail=exact), ';' always ends a method")


def split_methods(text) -> list[str]:
    """Split a method list (see METHOD_LIST_HELP) into spec strings; a list of strings is split item by item.

    'phong,binary:k=2,tail=exact;slerp' -> ['phong', 'binary:k=2,tail=exact', 'slerp']. A key=value with no
    method before it (at the start, or right after a ';') is a MethodSpecError. The specs are not parsed
    here: `parse_method` reports unknown names and parameters."""
    if isinstance(text, MethodSpec):
        return [str(text)]
    if not isinstance(text, str):
        try:
            items = list(text)
        except TypeError:
            raise MethodSpecError(f"methods: must be a method list like 'gouraud,phong' or a list of specs, "
                                  f"got {type(text).__name__}") from None
        return [s for t in items for s in split_methods(t)]
    specs: list[str] = []
    for chunk in text.split(";"):
        current: str | None = None
        for tok in (t.strip() for t in chunk.split(",")):
            if not tok:
                continue
            continues = "=" in tok and ":" not in tok.partition("=")[0]
            if continues:
                if current is None:
                    raise MethodSpecError(f"methods: {tok!r} is a parameter with no method before it in "
                                          f"{text.strip()!r} ({METHOD_LIST_HELP})")
                current += ("," if ":" in current else ":") + tok
            else:
                if current is not None:
                    specs.append(current)
                current = tok
        if current is not None:
            specs.append(current)
    return specs


def methods_table() -> list[dict]:
    """Every method with its parameters, as `shadelab methods --json` prints it (and the viewer serves)."""
    return [{"name": m.name, "summary": m.summary, "kind": m.kind.name.lower(), "inputs": m.inputs.name.lower(),
             "params": [{"name": p.name, "default": p.default, "type": p.kind,
                         **({"choices": list(p.choices)} if p.kind == "choice" else {"min": p.lo, "max": p.hi}),
                         **({"words": [w for w, _ in p.words]} if p.words else {}),
                         **({"only_with": {p.only_with[0]: p.only_with[1]}} if p.only_with else {}),
                         "values_text": p.values_text, "help": p.help} for p in m.params]}
            for m in METHODS.values()]
