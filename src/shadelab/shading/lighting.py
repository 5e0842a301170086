"""Blinn-Phong lighting of SCENE.md, evaluated over a row range of a band's G-buffer.

    c = ka·ambient·color + Σ_lights light.color · (kd·color·max(0, N·L) + ks·max(0, N·H)^shininess)

with H = normalize(L + V) and the specular term 0 where N·L <= 0. Loops run over contiguous pixels with the
light loop outside, so numba vectorises them. The same functions light Gouraud's vertices and flat faces
(as a one-row buffer), so there is one lighting source in the project.

Uniform layout (`uni`, float32): [0:3] ka·ambient·color, [3:6] kd·color, [6] ks, [7] shininess.
Lights: `lsrc[l]` = index of the G-buffer vector holding L (point light) or -1 with `lconst[l]` the unit
direction (directional light); `lcol[l]` its colour. `vsrc` likewise for V (-1: infinite viewer, `vconst`).
`ipow` >= 0: integer shininess (exact repeated squaring, vectorised); -1: general `pow`.
"""
import numpy as np

from .._jit import kernel
from ..spans.scalar import ONE, ZERO

TINY = np.float32(1e-18)  # powers below this are set to 0: invisible (<< 1/255) and no float32 denormals


@kernel(stage="normalize")
def normalize_range(g, nvec, row, xa, xb):
    """Normalise vectors 0..nvec-1 of g[:, row, xa:xb] in place; a zero vector stays zero."""
    for j in range(nvec):
        c = 3 * j
        for x in range(xa, xb):
            vx = g[c, row, x]
            vy = g[c + 1, row, x]
            vz = g[c + 2, row, x]
            d = vx * vx + vy * vy + vz * vz
            inv = ONE / np.sqrt(d) if d > ZERO else ZERO
            g[c, row, x] = vx * inv
            g[c + 1, row, x] = vy * inv
            g[c + 2, row, x] = vz * inv


@kernel(stage="shade")
def _power_range(p, r, xa, xb, ipow, shininess):
    """r[x] = p[x]^shininess for p in [0, 1] (p is destroyed)."""
    if ipow >= 0:
        for x in range(xa, xb):
            r[x] = ONE
        e = ipow
        while e > 0:
            if e & 1:
                for x in range(xa, xb):
                    v = r[x] * p[x]
                    r[x] = v if v > TINY else ZERO
            e >>= 1
            if e > 0:
                for x in range(xa, xb):
                    v = p[x] * p[x]
                    p[x] = v if v > TINY else ZERO
    else:
        for x in range(xa, xb):
            v = p[x]
            r[x] = v ** shininess if v > ZERO else ZERO


@kernel(stage="shade")
def shade_range(g, nvec, row, xa, xb, lsrc, lconst, lcol, vsrc, vconst, uni, ipow, acc, work):
    """Light pixels xa..xb-1 of row `row` of unit-vector G-buffer `g` into acc[0:3, x] (unclamped).

    `work` is (4, >= xb) float32 scratch."""
    for c in range(3):
        a = uni[c]
        for x in range(xa, xb):
            acc[c, x] = a
    ks = uni[6]
    for li in range(lsrc.shape[0]):
        cl = 3 * lsrc[li]
        cv = 3 * vsrc
        lcx, lcy, lcz = lconst[li, 0], lconst[li, 1], lconst[li, 2]
        vcx, vcy, vcz = vconst[0], vconst[1], vconst[2]
        for x in range(xa, xb):
            nx = g[0, row, x]
            ny = g[1, row, x]
            nz = g[2, row, x]
            if cl >= 0:
                lx = g[cl, row, x]
                ly = g[cl + 1, row, x]
                lz = g[cl + 2, row, x]
            else:
                lx, ly, lz = lcx, lcy, lcz
            if cv >= 0:
                vx = g[cv, row, x]
                vy = g[cv + 1, row, x]
                vz = g[cv + 2, row, x]
            else:
                vx, vy, vz = vcx, vcy, vcz
            ndl = nx * lx + ny * ly + nz * lz
            hx = lx + vx
            hy = ly + vy
            hz = lz + vz
            hd = hx * hx + hy * hy + hz * hz
            hinv = ONE / np.sqrt(hd) if hd > ZERO else ZERO
            ndh = (nx * hx + ny * hy + nz * hz) * hinv
            work[0, x] = ndl if ndl > ZERO else ZERO
            work[1, x] = ndh if ndh > ZERO else ZERO
            work[3, x] = ks if ndl > ZERO else ZERO
        _power_range(work[1], work[2], xa, xb, ipow, uni[7])
        for c in range(3):
            lc = lcol[li, c]
            kdc = uni[3 + c]
            for x in range(xa, xb):
                acc[c, x] += lc * (kdc * work[0, x] + work[3, x] * work[2, x])
