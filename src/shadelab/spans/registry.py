"""Span methods by name: their parameters, what they output, and the spec strings `NAME[:key=value,...]`.

A method is described here once; `dispatch.fill_spans` routes a batch of spans to its kernel by
`method_id`. Adding a method means a kernel module, one `MethodInfo` below and its batch loop and branch in
`dispatch.py`, never a change to the rasterizer.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import MethodSpecError

# What a method writes into the band's G-buffer for each pixel of its span.
KIND_RAW = 0    # unnormalised vectors: the shade stage normalises them (vectorised) and lights
KIND_UNIT = 1   # unit vectors: the shade stage lights them as they are
KIND_COLOR = 2  # final RGB: written to the frame as is

# Which attributes the rasterizer hands to the method at the span's ends.
ATTR_VECTORS = 0  # N, L per point light, V for a local viewer (x 1/w with perspective)
ATTR_COLOR = 1    # Gouraud vertex colour x q, and q (q = 1/w with perspective, 1 with affine)
ATTR_FACE = 2     # the face's flat colour (constant over the span)

FLAT, GOURAUD, PHONG, PHONG_SCALAR, SLERP, BINARY, EQUAL_ANGLE = range(7)


@dataclass(frozen=True)
class Param:
    name: str
    default: object
    kind: str  # "int" | "choice"
    help: str
    lo: int | None = None
    hi: int | None = None
    choices: tuple[str, ...] = ()

    def parse(self, method: str, text: str):
        if self.kind == "int":
            try:
                v = int(text)
            except ValueError:
                raise MethodSpecError(f"{method}: {self.name} must be an integer, got {text!r}") from None
            if (self.lo is not None and v < self.lo) or (self.hi is not None and v > self.hi):
                raise MethodSpecError(f"{method}: {self.name} must be in {self.lo}..{self.hi}, got {v}")
            return v
        if text not in self.choices:
            raise MethodSpecError(f"{method}: {self.name} must be one of {'|'.join(self.choices)}, got {text!r}")
        return text


@dataclass(frozen=True)
class MethodInfo:
    name: str
    method_id: int
    kind: int
    attrs: int
    summary: str
    params: tuple[Param, ...] = ()
    interpolates_normals: bool = True

    def encode(self, values: dict) -> np.ndarray:
        """Parameters as the int64 array the kernels read (ints as is, choices as their index)."""
        out = []
        for p in self.params:
            v = values[p.name]
            out.append(p.choices.index(v) if p.kind == "choice" else int(v))
        out += [0] * (4 - len(out))
        return np.asarray(out, dtype=np.int64)


@dataclass(frozen=True)
class MethodSpec:
    """A parsed spec string: the method and its full parameter set (defaults filled in)."""

    info: MethodInfo
    params: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.info.name

    @property
    def iparams(self) -> np.ndarray:
        return self.info.encode(self.params)

    def __str__(self) -> str:
        if not self.info.params:
            return self.info.name
        return self.info.name + ":" + ",".join(f"{p.name}={self.params[p.name]}" for p in self.info.params)


_K = Param("k", 2, "int", "segments of 2^k pixels", lo=1, hi=10)
_TAIL = Param("tail", "extend", "choice",
              "extend: the last segment reaches past the span end (extrapolated endpoint, the paper's rule); "
              "exact: the remainder is covered by smaller power-of-two segments ending on the span",
              choices=("extend", "exact"))
_DIVISOR = Param("divisor", "per-point", "choice",
                 "per-point: every interior point computes d = sqrt(2 + d_parent) and 3 divisions (the paper's "
                 "count); shared: d_j and 1/d_j once per level per segment, 3 multiplications per point",
                 choices=("per-point", "shared"))
_K_EA = Param("k", 0, "int", "re-anchor on the normalised lerp every 2^k pixels (0: only at the span ends)",
              lo=0, hi=10)

METHODS: dict[str, MethodInfo] = {}


def register(info: MethodInfo) -> MethodInfo:
    METHODS[info.name] = info
    return info


register(MethodInfo("flat", FLAT, KIND_COLOR, ATTR_FACE,
                    "one colour per face: lighting at the centroid with the face normal, clamped",
                    interpolates_normals=False))
register(MethodInfo("gouraud", GOURAUD, KIND_COLOR, ATTR_COLOR,
                    "lighting at the vertices, clamped there, colour interpolated (fixed-function GL)",
                    interpolates_normals=False))
register(MethodInfo("phong", PHONG, KIND_RAW, ATTR_VECTORS,
                    "exact Phong, fastest path: lerp into a block, then vectorised rsqrt normalise + shade"))
register(MethodInfo("phong-scalar", PHONG_SCALAR, KIND_UNIT, ATTR_VECTORS,
                    "classic Phong as the paper counts it: per pixel N += dN, sqrt, 3 divisions per vector"))
register(MethodInfo("slerp", SLERP, KIND_UNIT, ATTR_VECTORS,
                    "angular interpolation per pixel between the span's normalised ends (2 sines per pixel)"))
register(MethodInfo("binary", BINARY, KIND_UNIT, ATTR_VECTORS,
                    "the paper: DDA to 2^k-pixel segment ends, normalise those, bisect the interior by (1)",
                    params=(_K, _TAIL, _DIVISOR)))
register(MethodInfo("equal-angle", EQUAL_ANGLE, KIND_UNIT, ATTR_VECTORS,
                    "Barrera et al. 2004: v+ = 2cos(phi) v - v- (difference form), re-anchored every 2^k px",
                    params=(_K_EA,)))


def parse_method(spec: "str | MethodSpec") -> MethodSpec:
    """Parse `NAME[:key=value,...]`; unknown names or keys and bad values raise MethodSpecError."""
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
    if rest.strip():
        for item in rest.split(","):
            key, eq, val = item.partition("=")
            key, val = key.strip(), val.strip()
            if not eq or not key:
                raise MethodSpecError(f"{name}: expected key=value, got {item.strip()!r}")
            if key not in by_name:
                known = ", ".join(by_name) or "none"
                raise MethodSpecError(f"{name}: unknown parameter {key!r} (parameters: {known})")
            values[key] = by_name[key].parse(name, val)
    return MethodSpec(info, values)
