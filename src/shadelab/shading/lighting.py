"""Blinn-Phong lighting of SCENE.md, evaluated over a row range of a G-buffer.

    c = ka·ambient·color + Σ_lights light.color · (kd·color·max(0, N·L) + ks·max(0, N·H)^shininess)

with H = normalize(L + V) and the specular term 0 where N·L <= 0. Loops run over contiguous pixels with the
light loop outside, so numba vectorises them. The same functions light Gouraud's vertices and flat faces
(as a one-row buffer), so there is one lighting source in the project.

`Lighting` is the bundle the kernels receive, and `lighting_for(scene)` the one place that builds it from
a scene: the renderer, the benchmark (`standard_scene`) and the operation counter all go through it.
The G-buffer holds the varying vectors N, then L per point light, then V for a local viewer; a
directional light or an infinite viewer is a constant of the bundle instead.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import camera as cam
from .._jit import ONE, ZERO, kernel

TINY = np.float32(1e-18)  # powers below this are set to 0: invisible (<< 1/255) and no float32 denormals


class Lighting(NamedTuple):
    """What the shading stage needs besides the G-buffer, with named fields (float32 unless noted)."""

    nvec: int            # varying vectors in the G-buffer: N, L per point light, V (local viewer)
    lsrc: np.ndarray     # (nl,) int64: G-buffer vector of light l's L, or -1 for a directional light
    lconst: np.ndarray   # (nl, 3): a directional light's unit L (unused for point lights)
    lcol: np.ndarray     # (nl, 3): light colours
    vsrc: int            # G-buffer vector of V, or -1 for an infinite viewer
    vconst: np.ndarray   # (3,): the infinite viewer's unit V
    ambient: np.ndarray  # (3,): ka · ambient · color
    diffuse: np.ndarray  # (3,): kd · color
    ks: np.float32
    shininess: np.float32
    ipow: int            # integer shininess (exact repeated squaring), or -1 for the general pow


def lighting_for(scene) -> Lighting:
    """The lighting bundle of a scene (SCENE.md), in float32 as GL computes."""
    m = scene.material
    color = np.asarray(m.color, np.float32)
    point = [li for li in scene.lights if li.type == "point"]
    nvec = 1 + len(point) + (1 if scene.viewer == "local" else 0)
    lsrc, lconst, lcol = [], [], []
    pi = 0
    for light in scene.lights:
        if light.type == "point":
            pi += 1
            lsrc.append(pi)
            lconst.append((0.0, 0.0, 0.0))
        else:
            d = -np.asarray(light.direction, np.float64)
            lsrc.append(-1)
            lconst.append(tuple(d / np.linalg.norm(d)))
        lcol.append(light.color)
    if scene.viewer == "local":
        vsrc, vconst = 1 + len(point), np.zeros(3)
    else:
        vsrc, vconst = -1, -cam.forward(scene.camera.eye, scene.camera.target)
    s = float(m.shininess)
    return Lighting(
        nvec=nvec, lsrc=np.asarray(lsrc, np.int64), lconst=np.asarray(lconst, np.float32).reshape(-1, 3),
        lcol=np.asarray(lcol, np.float32).reshape(-1, 3), vsrc=int(vsrc), vconst=np.asarray(vconst, np.float32),
        ambient=np.float32(m.ka) * np.asarray(scene.ambient, np.float32) * color,
        diffuse=np.float32(m.kd) * color, ks=np.float32(m.ks), shininess=np.float32(m.shininess),
        ipow=int(s) if s == int(s) and s <= 1 << 20 else -1)


def point_light_positions(scene) -> np.ndarray:
    """(L, 3) float64 positions of the point lights, in scene order (the order of the L vectors)."""
    return np.asarray([li.position for li in scene.lights if li.type == "point"], np.float64).reshape(-1, 3)


def standard_scene(vectors: str):
    """The scene the benchmark and the operation counter light with: the default scene with shininess 32
    (an integer: exact repeated squaring, 5 squarings and 1 multiply), and for `vectors` "N" one
    directional light and an infinite viewer (only N varies), "NLV" one point light and a local viewer
    (N, L and V vary)."""
    from ..scene import Scene, default_scene_dict

    d = default_scene_dict()
    if vectors == "N":
        d.update(lights=[{"type": "directional", "direction": [0.4, -0.5, -0.77], "color": [1, 1, 1]}],
                 viewer="infinite")
    elif vectors == "NLV":
        d.update(lights=[{"type": "point", "position": [-3.0, 4.0, 5.0], "color": [1, 1, 1]}], viewer="local")
    else:
        raise ValueError(f"vectors must be 'N' or 'NLV', got {vectors!r}")
    d["material"]["shininess"] = 32.0
    return Scene.from_dict(d)


@kernel(stage="normalize")
def normalize_planes(gx, gy, gz, n):
    """Normalise n vectors stored as three planes, in place; a zero vector stays zero.

    A function of its own (not inlined): inlined into the loop over vectors, LLVM stops vectorising it
    (measured: 9 ns/px instead of 0.4 for three vectors)."""
    for i in range(n):
        vx = gx[i]
        vy = gy[i]
        vz = gz[i]
        d = vx * vx + vy * vy + vz * vz
        inv = ONE / np.sqrt(d) if d > ZERO else ZERO
        gx[i] = vx * inv
        gy[i] = vy * inv
        gz[i] = vz * inv


@kernel(stage="normalize")
def normalize_range(g, nvec, row, xa, xb):
    """Normalise vectors 0..nvec-1 of g[:, row, xa:xb] in place; a zero vector stays zero."""
    for j in range(nvec):
        # views from index 0: numba's index wraparound for a possibly negative start would otherwise
        # block vectorisation
        normalize_planes(g[3 * j, row, xa:xb], g[3 * j + 1, row, xa:xb], g[3 * j + 2, row, xa:xb], xb - xa)


@kernel(stage="shade")
def _power_range(p, r, n, ipow, shininess):
    """r[i] = p[i]^shininess for p in [0, 1], i < n (p is destroyed)."""
    if ipow >= 0:
        for i in range(n):
            r[i] = ONE
        e = ipow
        while e > 0:
            if e & 1:
                for i in range(n):
                    v = r[i] * p[i]
                    r[i] = v if v > TINY else ZERO
            e >>= 1
            if e > 0:
                for i in range(n):
                    v = p[i] * p[i]
                    p[i] = v if v > TINY else ZERO
    else:
        for i in range(n):
            v = p[i]
            r[i] = v ** shininess if v > ZERO else ZERO


@kernel(stage="shade")
def shade_range(g, row, xa, xb, light, acc, work):
    """Light pixels xa..xb-1 of row `row` of unit-vector G-buffer `g` into acc[0:3, 0:xb-xa] (unclamped).

    `light` is a Lighting; `work` is (4, >= xb-xa) float32 scratch."""
    n = xb - xa
    # the bundle's fields as locals: a field read inside a loop costs a reference count per access
    lsrc, lconst, lcol, vsrc, vconst = light.lsrc, light.lconst, light.lcol, light.vsrc, light.vconst
    ambient, diffuse, ks, shininess, ipow = light.ambient, light.diffuse, light.ks, light.shininess, light.ipow
    for c in range(3):
        a = ambient[c]
        ac = acc[c]
        for i in range(n):
            ac[i] = a
    nx_ = g[0, row, xa:xb]
    ny_ = g[1, row, xa:xb]
    nz_ = g[2, row, xa:xb]
    diff = work[0]
    base = work[1]
    spec = work[2]
    kspec = work[3]
    for li in range(lsrc.shape[0]):
        cl = 3 * lsrc[li]
        cv = 3 * vsrc
        lvar = cl >= 0
        vvar = cv >= 0
        # constant vectors read plane 0 (any valid plane) and are replaced by the uniform below
        lx_ = g[cl if lvar else 0, row, xa:xb]
        ly_ = g[cl + 1 if lvar else 0, row, xa:xb]
        lz_ = g[cl + 2 if lvar else 0, row, xa:xb]
        vx_ = g[cv if vvar else 0, row, xa:xb]
        vy_ = g[cv + 1 if vvar else 0, row, xa:xb]
        vz_ = g[cv + 2 if vvar else 0, row, xa:xb]
        lcx, lcy, lcz = lconst[li, 0], lconst[li, 1], lconst[li, 2]
        vcx, vcy, vcz = vconst[0], vconst[1], vconst[2]
        for i in range(n):
            nx = nx_[i]
            ny = ny_[i]
            nz = nz_[i]
            lx = lx_[i] if lvar else lcx
            ly = ly_[i] if lvar else lcy
            lz = lz_[i] if lvar else lcz
            vx = vx_[i] if vvar else vcx
            vy = vy_[i] if vvar else vcy
            vz = vz_[i] if vvar else vcz
            ndl = nx * lx + ny * ly + nz * lz
            hx = lx + vx
            hy = ly + vy
            hz = lz + vz
            hd = hx * hx + hy * hy + hz * hz
            hinv = ONE / np.sqrt(hd) if hd > ZERO else ZERO
            ndh = (nx * hx + ny * hy + nz * hz) * hinv
            diff[i] = ndl if ndl > ZERO else ZERO
            base[i] = ndh if ndh > ZERO else ZERO
            kspec[i] = ks if ndl > ZERO else ZERO
        _power_range(base, spec, n, ipow, shininess)
        for c in range(3):
            lc = lcol[li, c]
            kdc = diffuse[c]
            ac = acc[c]
            for i in range(n):
                ac[i] += lc * (kdc * diff[i] + kspec[i] * spec[i])


def light_points(scene, light: Lighting, P: np.ndarray, N: np.ndarray) -> np.ndarray:
    """Lighting at n points (vertices or face centroids), clamped to [0, 1]: (n, 3) float32.

    Runs the same normalise and shade kernels as the per-pixel path, on a one-row buffer."""
    from ..geometry.vertex import point_vectors

    n = P.shape[0]
    g = point_vectors(np.ascontiguousarray(P, np.float64), np.ascontiguousarray(N, np.float64),
                      point_light_positions(scene), np.asarray(scene.camera.eye, np.float64),
                      scene.viewer == "local")
    normalize_range(g, light.nvec, 0, 0, n)
    acc = np.empty((3, n), np.float32)
    work = np.empty((4, n), np.float32)
    shade_range(g, 0, 0, n, light, acc, work)
    return np.clip(acc.T, 0.0, 1.0).astype(np.float32)
