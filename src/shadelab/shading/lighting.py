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
def shade_range(g, nvec, row, xa, xb, lsrc, lconst, lcol, vsrc, vconst, uni, ipow, acc, work):
    """Light pixels xa..xb-1 of row `row` of unit-vector G-buffer `g` into acc[0:3, 0:xb-xa] (unclamped).

    `work` is (4, >= xb-xa) float32 scratch."""
    n = xb - xa
    for c in range(3):
        a = uni[c]
        ac = acc[c]
        for i in range(n):
            ac[i] = a
    ks = uni[6]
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
        _power_range(base, spec, n, ipow, uni[7])
        for c in range(3):
            lc = lcol[li, c]
            kdc = uni[3 + c]
            ac = acc[c]
            for i in range(n):
                ac[i] += lc * (kdc * diff[i] + kspec[i] * spec[i])
