"""`equal-angle`: Barrera, Hast and Bengtsson, "Faster shading by equal angle interpolation of vectors"
(IEEE TVCG 2004).

Between two unit vectors A, B at angle θ, the points at equal angle steps φ = θ / m obey

    v_(i+1) = 2 cos(φ) v_i - v_(i-1)

so after a per-segment setup each pixel costs 3 multiplications and 3 additions per vector and no square root.
In float32 that plain form drifts on long spans (2 cos φ rounds toward 2; 0.47° was measured), so it runs in the
equivalent difference (Reinsch) form

    u_(i+1) = u_i - κ v_i,   v_(i+1) = v_i + u_(i+1),   κ = 2 - 2 cos φ = 4 sin²(φ/2)

with κ from sin(φ/2), which has no cancellation. The first step comes from the unit tangent T at A toward B,
T = normalize((B - A) - ((B - A).A) A), as v_1 - v_0 = sin φ T - (κ/2) A, also free of cancellation.

The ends are re-anchored every 2^k pixels: segment ends at pixels 0, S, 2S, ... and n - 1 are
normalize(a0 + i da) (k = 0: one segment, the whole span). θ = atan2(|A x B|, A . B).

k=auto,budget=B: the period per span and vector from binary:k=auto's error bound (`bound.choose_period`):
the interior of a segment is slerp between its re-anchored (Phong) ends, so its error against Phong is the
linear-interpolation error of the angle, at most S^2 / 8 max|psi''| on a segment of S pixels (the last,
shorter segment less). Each vector gets the largest period 2^k within the budget (k = 0: every pixel
re-anchored, i.e. Phong; a period of n - 1 or more: the whole span, as the fixed k = 0).

Fallbacks: θ = 0 (T is the zero vector): every interior pixel is A. θ > π - 1e-3 (antiparallel ends, no
unique arc), or an end is the zero vector: that segment's interior pixels are Phong, normalize(a0 + i da), the
zero vector where that is 0.
"""
import numpy as np

from .._jit import HALF, ZERO, kernel
from ..errors import MethodSpecError
from .batch import generic_batch
from .bound import budget_limit, choice_counts, choose_period
from .budget import DEFAULT_BUDGET
from .counts import LERP3, NORMALIZE3, add, ops, zero
from .registry import FLOAT_UNIT, Inputs, Kind, Method, Param, register, slots
from .scalar import normalize3, phong_points, raw_at, span_vector, store3

FOUR = np.float32(4.0)
ANTI_ANGLE = np.float32(np.pi - 1e-3)


@kernel(stage="normalize", inline="always")
def equal_angle_segment(out, c, row, x0, L0, m, ax, ay, az, bx, by, bz, rx, ry, rz, dx, dy, dz):
    """Interior pixels 1..m-1 of the segment from span pixel L0 (unit end A) to L0 + m (unit end B)."""
    xs = x0 + L0
    cx = ay * bz - az * by
    cy = az * bx - ax * bz
    cz = ax * by - ay * bx
    th = np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz)
    zero_end = (ax == ZERO and ay == ZERO and az == ZERO) or (bx == ZERO and by == ZERO and bz == ZERO)
    if th > ANTI_ANGLE or zero_end:
        phong_points(out, c, row, xs, L0, 1, m, rx, ry, rz, dx, dy, dz)
        return
    ex, ey, ez = bx - ax, by - ay, bz - az
    p = ex * ax + ey * ay + ez * az
    tx, ty, tz = normalize3(ex - p * ax, ey - p * ay, ez - p * az)
    phi = th / np.float32(m)
    sh = np.sin(phi * HALF)
    kappa = FOUR * sh * sh
    sp = np.sin(phi)
    hk = HALF * kappa
    # u_0 = u_1 + κ A, so that the loop's first "u -= κ v" gives u_1 = sin φ T - (κ/2) A
    ux, uy, uz = sp * tx + hk * ax, sp * ty + hk * ay, sp * tz + hk * az
    vx, vy, vz = ax, ay, az
    for i in range(1, m):
        ux -= kappa * vx
        uy -= kappa * vy
        uz -= kappa * vz
        vx += ux
        vy += uy
        vz += uz
        store3(out, c, row, xs + i, vx, vy, vz)


@kernel(stage="normalize", inline="always")
def _fill_periods(n, a0, da, c, out, row, x0, S):
    """The vector whose components start at c of one span: re-anchored on the normalised lerp every S
    pixels, equal-angle steps between (equal_angle_segment)."""
    last = n - 1
    rx, ry, rz, dx, dy, dz = span_vector(a0, da, c)
    ax, ay, az = normalize3(rx, ry, rz)
    store3(out, c, row, x0, ax, ay, az)
    L0 = 0
    while L0 < last:
        m = last - L0
        if m > S:
            m = S
        L1 = L0 + m
        px, py, pz = raw_at(rx, ry, rz, dx, dy, dz, L1)
        bx, by, bz = normalize3(px, py, pz)
        store3(out, c, row, x0 + L1, bx, by, bz)
        if m > 1:
            equal_angle_segment(out, c, row, x0, L0, m, ax, ay, az, bx, by, bz, rx, ry, rz, dx, dy, dz)
        ax, ay, az = bx, by, bz
        L0 = L1


@kernel(stage="normalize", inline="always")
def fill_equal_angle(n, a0, da, c, out, row, x0, tmp, params):
    """A fixed period: 2^k pixels (k = 0: the whole span)."""
    k = params[K_AT]
    _fill_periods(n, a0, da, c, out, row, x0, n - 1 if k == 0 else 1 << k)


@kernel(stage="normalize", inline="always")
def fill_equal_angle_auto(n, a0, da, c, out, row, x0, tmp, params):
    """k=auto: the period from the bound, for this vector (module doc)."""
    rx, ry, rz, dx, dy, dz = span_vector(a0, da, c)
    S = 1 << choose_period(n, rx, ry, rz, dx, dy, dz, np.float32(params[BUDGET_AT] * BUDGET_TO_LIMIT))
    _fill_periods(n, a0, da, c, out, row, x0, S)


def _segment_counts(m):
    # cross, |cross|^2, sqrt, dot, atan2; 2 zero-end tests, antiparallel test
    c = ops(mul=12, add=7, sqrt=1, trig=1, cmp=3)
    add(c, ops(add=3))                            # E = B - A
    add(c, ops(mul=3, add=2))                     # p = E.A
    add(c, ops(mul=3, add=3))                     # E - p A
    add(c, NORMALIZE3)                            # T
    add(c, ops(div=1, mul=4, trig=2))             # phi = th/m, sin(phi/2), kappa = 4 sh sh, sin(phi), kappa/2
    add(c, ops(mul=6, add=3))                     # u_0 = sin(phi) T + (kappa/2) A
    add(c, ops(mul=3, add=6), m - 1)              # per interior pixel: u -= kappa v; v += u
    return c


def _period_counts(X, S):
    """Segments of S pixels from pixel 0, the last one ending at X - 1: each end by lerp and normalize3,
    each interior by equal_angle_segment."""
    ip, nm = zero(), dict(NORMALIZE3)
    last = X - 1
    L0 = 0
    while L0 < last:
        m = min(S, last - L0)
        add(ip, LERP3)
        add(nm, NORMALIZE3)
        if m > 1:
            add(nm, _segment_counts(m))
        L0 += m
    return ip, nm


def counts(X, p):
    if p["k"] == "auto":
        raise MethodSpecError("equal-angle:k=auto: its counts depend on the span's vectors (the period is chosen "
                              "per span); they are counted from the run (shadelab ops -m equal-angle:k=auto)")
    k = int(p["k"])
    return _period_counts(X, max(X - 1, 1) if k == 0 else 1 << k)


def auto_counts(X, p, kk, peaks=0):
    """k=auto, one vector: the counts of the period 2^kk chosen for the span (`bound.choose_period`) and of
    the choice (`bound.choice_counts`, `peaks` as there; and 1 / lim^2 from the budget: 1 mul, 1 div, per
    span and vector)."""
    ip, nm = _period_counts(X, 1 << kk)
    if X > 2:
        add(nm, choice_counts(1, peaks))
        add(nm, ops(mul=1, div=1))
    return ip, nm


K = Param("k", 0, "int", "re-anchor on the normalised lerp every 2^k pixels (0: only at the span ends); auto: the "
          "period per span and vector from the error bound and `budget`", lo=0, hi=10, words=(("auto", -1),))
BUDGET = Param("budget", DEFAULT_BUDGET, "float",
               "k=auto: the largest error allowed against exact Phong, in degrees of normal angle (each span's "
               "vector gets the longest period 2^k whose bound stays within it; docs/methods.md)", lo=0.0, hi=90.0,
               only_with=("k", "auto"))
PARAMS = (K, BUDGET)

K_AT, BUDGET_AT = slots(PARAMS, "k", "budget")  # what the kernel reads, by name (registry.slots)
AUTO = dict(K.words)["auto"]
BUDGET_TO_LIMIT = FLOAT_UNIT * budget_limit(1.0)  # the encoded budget -> 8 budget in radians

def variant(values: dict) -> str:
    """The batch loop a spec's parameters select: a fixed period or k=auto's."""
    return "auto" if values["k"] == "auto" else "fixed"


METHOD = register(Method("equal-angle", Kind.UNIT, Inputs.VECTORS,
                         "Barrera et al. 2004: v+ = 2cos(phi) v - v- (difference form), re-anchored every 2^k px",
                         params=PARAMS, counts=counts, variant=variant,
                         # one loop per choice of period, so a fixed-k spec does not compile k=auto's bound
                         variants={"fixed": generic_batch(fill_equal_angle, True),
                                   "auto": generic_batch(fill_equal_angle_auto, True)}))
