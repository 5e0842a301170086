"""Span methods slerp, binary and equal-angle: properties of one span against float64 references, edge
cases, the counting (uncompiled) path, and a rendered low-poly sphere against phong."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shadelab.errors import MethodSpecError
from shadelab.spans.binary import fill_binary
from shadelab.spans.equal_angle import fill_equal_angle
from shadelab.spans.registry import METHODS, Inputs, Kind, parse_method
from shadelab.spans.slerp import fill_slerp

from conftest import mesh_path

PROP = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ----------------------------------------------------------------------------- helpers

def unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def angle(u, r):
    """Angle in radians between rows of u and r (float64, atan2 form)."""
    u = np.asarray(u, np.float64)
    r = np.asarray(r, np.float64)
    return np.arctan2(np.linalg.norm(np.cross(u, r), axis=-1), np.sum(u * r, axis=-1))


def slerp64(a, b, w):
    """Rows of slerp between unit a and b (float64) at weights w."""
    a, b = unit(a), unit(b)
    th = angle(a, b)
    w = np.asarray(w, np.float64)[:, None]
    if th < 1e-12:
        return np.repeat(a[None], len(w), 0)
    return (np.sin((1 - w) * th) * a + np.sin(w * th) * b) / np.sin(th)


def span_inputs(na, nb, n, la=1.0, lb=1.0):
    """a0, da (float32) of a span of n pixels from la*na to lb*nb."""
    a0 = (la * np.asarray(na, np.float64)).astype(np.float32)
    end = lb * np.asarray(nb, np.float64)
    da = ((end - a0) / max(n - 1, 1)).astype(np.float32)
    return a0, da


def run(name, n, a0, da, **params):
    """Compiled fill of one span with one vector; returns (n, 3) float32."""
    a0 = np.asarray(a0, np.float32)
    da = np.asarray(da, np.float32)
    out = np.full((3, 1, n + 3), np.float32(7.0))  # 7: sentinel past the span must stay untouched
    tmp = np.zeros((3, 1, n + 2**10 + 2), np.float32)
    ip = parse_method(name + (":" + ",".join(f"{k}={v}" for k, v in params.items()) if params else "")).iparams
    fn = {"binary": fill_binary, "slerp": fill_slerp, "equal-angle": fill_equal_angle}[name]
    fn(n, a0, da, 0, out, 0, 0, tmp, ip)
    assert np.all(out[:, 0, n:] == 7.0), "wrote past the span"
    return out[:, 0, :n].T.copy()


def binary_segments(n, k, tail):
    """(start, size, extrapolated) of the segments binary uses on a span of n pixels."""
    S = 1 << k
    last = n - 1
    segs = []
    L0 = 0
    while L0 + S <= last:
        segs.append((L0, S, False))
        L0 += S
    if L0 < last:
        if tail == "extend":
            segs.append((L0, S, True))
        else:
            rem = last - L0
            for b in range(k - 1, -1, -1):
                if rem & (1 << b):
                    segs.append((L0, 1 << b, False))
                    L0 += 1 << b
    return segs


def binary_reference(n, a0, da, k, tail):
    """Segment ends: the float32 DDA values and their normalisation; every pixel: float64 slerp between its
    segment's normalised ends at its dyadic w. Returns (ref (n,3), is_end (n,), seg_angle (n,))."""
    a0 = np.asarray(a0, np.float32)
    da = np.asarray(da, np.float32)
    ref = np.zeros((n, 3))
    is_end = np.zeros(n, bool)
    seg_th = np.zeros(n)
    x = a0.copy()
    ref[0] = unit(x)
    is_end[0] = True
    for L0, size, _ in binary_segments(n, k, tail):
        x = (x + (da * np.float32(size)).astype(np.float32)).astype(np.float32)
        A, B = unit(ref[L0]), unit(x)
        hi = min(L0 + size, n - 1)
        w = (np.arange(L0, hi + 1) - L0) / size
        ref[L0:hi + 1] = slerp64(A, B, w)
        seg_th[L0:hi + 1] = angle(A, B)
        if L0 + size <= n - 1:
            ref[L0 + size] = x / np.linalg.norm(x.astype(np.float64))
            is_end[L0 + size] = True
    return ref, is_end, seg_th


def arc_excess(P, na, nb, parts=False):
    """How far (radians) each row of P lies outside the great-circle arc from na to nb (with parts=True:
    off the arc's plane, and past its ends along it, separately)."""
    na, nb = unit(na), unit(nb)
    th = angle(na, nb)
    nrm = unit(np.cross(na, nb))
    t = np.cross(nrm, na)
    P = unit(P)
    off = np.abs(np.arcsin(np.clip(P @ nrm, -1, 1)))
    a = np.arctan2(P @ t, P @ na)
    along = np.maximum(np.maximum(-a, a - th), 0.0)
    return (off, along) if parts else np.maximum(off, along)


@st.composite
def end_pair(draw, lo_deg=0.01, hi_deg=179.0):
    """Two unit vectors at an angle in [lo_deg, hi_deg], random orientation, and random raw lengths."""
    seed = draw(st.integers(0, 2**32 - 1))
    deg = draw(st.floats(lo_deg, hi_deg))
    rng = np.random.default_rng(seed)
    na = unit(rng.normal(size=3))
    p = unit(np.cross(na, rng.normal(size=3)))
    th = np.radians(deg)
    nb = np.cos(th) * na + np.sin(th) * p
    la, lb = (1.0, 1.0) if draw(st.booleans()) else rng.uniform(0.3, 3.0, 2)
    return na, nb, la, lb


# ----------------------------------------------------------------------------- registry

def test_registry_entries():
    for name in ("slerp", "binary", "equal-angle"):
        info = METHODS[name]
        assert info.kind == Kind.UNIT and info.inputs == Inputs.VECTORS
        assert info.summary and info.id >= 0
    s = parse_method("binary")
    assert s.params == {"k": 2, "tail": "extend", "divisor": "per-point", "layout": "scalar", "budget": None}
    assert list(s.iparams) == [2, 0, 0, 0, 0]
    s = parse_method("binary:k=5,tail=exact,divisor=shared")
    assert list(s.iparams) == [5, 1, 1, 0, 0] and str(s) == "binary:k=5,tail=exact,divisor=shared,layout=scalar"
    s = parse_method("binary:layout=soa,k=3")
    assert list(s.iparams) == [3, 0, 0, 1, 0] and str(s) == "binary:k=3,tail=extend,divisor=per-point,layout=soa"
    s = parse_method("binary:k=auto,budget=0.25")  # k=auto as its code 0, the budget in 1e-9 degrees
    assert list(s.iparams) == [0, 0, 0, 0, 250_000_000] and str(s).endswith("layout=scalar,budget=0.25")
    assert list(parse_method("equal-angle").iparams) == [0, 0, 0, 0, 0]
    assert list(parse_method("equal-angle:k=3").iparams) == [3, 0, 0, 0, 0]
    for bad in ("binary:k=0", "binary:k=11", "binary:tail=clip", "binary:divisor=none", "equal-angle:k=11",
                "slerp:k=1"):
        with pytest.raises(MethodSpecError):
            parse_method(bad)


# ----------------------------------------------------------------------------- properties

@PROP
@given(end_pair(), st.integers(1, 2000), st.integers(1, 10), st.sampled_from(["extend", "exact"]))
def test_binary_properties(ends, n, k, tail):
    na, nb, la, lb = ends
    a0, da = span_inputs(na, nb, n, la, lb)
    pp = run("binary", n, a0, da, k=k, tail=tail)
    sh = run("binary", n, a0, da, k=k, tail=tail, divisor="shared")
    for o in (pp, sh):
        assert np.abs(np.linalg.norm(o.astype(np.float64), axis=1) - 1).max() < 1e-5
    ref, is_end, seg_th = binary_reference(n, a0, da, k, tail)
    # segment ends are the normalised DDA values
    assert np.abs(pp[is_end] - ref[is_end]).max() < 1e-6
    # interior points are the slerp between the segment's normalised ends at their dyadic w
    ok = seg_th < np.pi - 2e-3  # nearer antiparallel: documented fallback, tested separately
    assert angle(pp[ok], ref[ok]).max(initial=0) < 1e-5
    # the shared divisor is the same formula up to float rounding
    assert angle(pp, sh).max() < 2e-6
    if tail == "exact" and n > 1:
        # nothing past the span's end direction (the DDA's own end, ref[-1]); off the arc's plane only by
        # the float32 DDA drift of the segment ends (random-walk rounding of up to 2000 additions)
        off, along = arc_excess(pp, a0, ref[-1], parts=True)
        assert along.max() < 1e-5
        assert off.max() < 1e-4


@PROP
@given(end_pair(), st.integers(1, 2000))
def test_slerp_properties(ends, n):
    na, nb, la, lb = ends
    a0, da = span_inputs(na, nb, n, la, lb)
    o = run("slerp", n, a0, da)
    assert np.abs(np.linalg.norm(o.astype(np.float64), axis=1) - 1).max() < 1e-5
    end = a0.astype(np.float32) + np.float32(n - 1) * da
    ref = slerp64(a0, end, np.arange(n) / max(n - 1, 1))
    # near 180° the arc's plane itself is only defined to ~rounding / sin θ (float32 ends)
    th = angle(a0, end)
    assert angle(o, ref).max() < 1e-5 + 2e-7 / max(np.sin(th), 1e-3)


@PROP
@given(end_pair(hi_deg=170.0), st.integers(1, 2000), st.integers(0, 10))
def test_equal_angle_properties(ends, n, k):
    """Equal-angle steps between normalised ends re-anchored every 2^k px (k=0: span ends) = slerp there.

    The float32 recurrence adds a small step to a unit vector every pixel, so it drifts by up to about half
    an ulp of 1 (6e-8) per pixel, in length and in angle: the bounds grow with the segment length m."""
    na, nb, la, lb = ends
    a0, da = span_inputs(na, nb, n, la, lb)
    o = run("equal-angle", n, a0, da, k=k)
    last = n - 1
    S = last if k == 0 else 1 << k
    drift = 6e-8 * min(S, max(last, 1))
    assert np.abs(np.linalg.norm(o.astype(np.float64), axis=1) - 1).max() < 1e-5 + drift
    ref = np.zeros((n, 3))
    ref[0] = unit(a0)
    L0 = 0
    while L0 < last:
        m = min(S, last - L0)
        e = a0.astype(np.float64) + (L0 + m) * da.astype(np.float64)
        ref[L0:L0 + m + 1] = slerp64(ref[L0], e, np.arange(m + 1) / m)
        L0 += m
    assert angle(o, ref).max() < 2e-5 + drift


# ----------------------------------------------------------------------------- edge cases

A = unit([0.3, 0.5, 0.8])
B = unit([0.6, -0.2, 0.7])


@pytest.mark.parametrize("k", [1, 2, 3, 5, 10])
@pytest.mark.parametrize("tail", ["extend", "exact"])
@pytest.mark.parametrize("divisor", ["per-point", "shared"])
def test_binary_lengths(k, tail, divisor):
    S = 1 << k
    for n in sorted({1, 2, 3, S - 1, S, S + 1, S + 2, 2 * S + 1, 3 * S + 3}):
        if n < 1:
            continue
        a0, da = span_inputs(A, B, n, 1.0, 1.7)
        o = run("binary", n, a0, da, k=k, tail=tail, divisor=divisor)
        assert np.all(np.isfinite(o))
        assert np.abs(np.linalg.norm(o, axis=1) - 1).max() < 1e-5
        ref, is_end, _ = binary_reference(n, a0, da, k, tail)
        assert angle(o, ref).max() < 1e-5
        if n == 1:
            assert np.allclose(o[0], unit(a0), atol=1e-7)


def test_binary_k_larger_than_span_extrapolates():
    """n = 3 at k = 4: one segment of 16 px whose end is extrapolated; exact uses a 2-px segment."""
    n = 3
    a0, da = span_inputs(A, B, n)
    ext = run("binary", n, a0, da, k=4)
    ex = run("binary", n, a0, da, k=4, tail="exact")
    far = a0.astype(np.float64) + 16 * da.astype(np.float64)
    assert angle(ext[1:2], slerp64(a0, far, [1 / 16]))[0] < 1e-6
    assert angle(ext[2:3], slerp64(a0, far, [2 / 16]))[0] < 1e-6
    assert angle(ex[2:3], unit(a0 + 2 * da)[None])[0] < 1e-6   # exact: last pixel is on the span


def test_extend_leaves_the_arc_exact_does_not():
    """k = 3 on 14 px whose raw vector shrinks (3 A -> 0.5 B): extend bisects towards an endpoint extrapolated
    2 px past the span, where the raw line has turned further, so pixels land past the span's end direction;
    exact stays on the arc. Both are also compared with Phong (normalised lerp) at each pixel."""
    k, n = 3, 14
    a0, da = span_inputs(A, unit([0.9, -0.4, 0.1]), n, 3.0, 0.5)
    end = a0.astype(np.float64) + (n - 1) * da.astype(np.float64)
    phong = unit(a0[None].astype(np.float64) + np.arange(n)[:, None] * da.astype(np.float64))
    ext = run("binary", n, a0, da, k=k)
    ex = run("binary", n, a0, da, k=k, tail="exact")
    assert arc_excess(ex, a0, end).max() < 1e-5
    assert arc_excess(ext, a0, end).max() > 0.1
    # the same span at unit raw lengths stays on the arc with extend, but is still far from Phong
    assert np.degrees(angle(ext, phong)).max() > 10.0
    a1, d1 = span_inputs(A, unit([0.9, -0.4, 0.1]), 10)
    ext1 = run("binary", 10, a1, d1, k=k)
    phong1 = unit(a1[None].astype(np.float64) + np.arange(10)[:, None] * d1.astype(np.float64))
    assert np.degrees(angle(ext1, phong1)).max() > 3.0


@pytest.mark.parametrize("name,params", [("binary", {"k": 2}), ("binary", {"k": 3, "tail": "exact"}),
                                         ("binary", {"k": 2, "divisor": "shared"}), ("slerp", {}),
                                         ("equal-angle", {"k": 0}), ("equal-angle", {"k": 2})])
def test_theta_zero(name, params):
    n = 9
    a0 = np.asarray(A, np.float32)
    da = np.zeros(3, np.float32)
    o = run(name, n, a0, da, **params)
    assert np.allclose(o, unit(a0)[None], atol=2e-7)
    o = run(name, n, a0 * np.float32(2), a0 * np.float32(0.25), **params)  # same direction, growing
    assert np.allclose(o, unit(a0)[None], atol=2e-7)


@pytest.mark.parametrize("name,params", [("binary", {"k": 2}), ("binary", {"k": 3, "tail": "exact"}),
                                         ("binary", {"k": 3, "divisor": "shared"}), ("slerp", {}),
                                         ("equal-angle", {"k": 0}), ("equal-angle", {"k": 1})])
@pytest.mark.parametrize("n", [3, 5, 9])
def test_theta_180_falls_back_to_phong(name, params, n):
    """Exactly antiparallel ends: no unique arc; the documented fallback is normalise(a0 + i da) (Phong),
    which passes through the zero vector at the midpoint of a symmetric span (zero-vector rule)."""
    a0 = np.asarray(A, np.float32)
    da = (np.float32(-2.0) * a0 / np.float32(n - 1)).astype(np.float32)
    o = run(name, n, a0, da, **params)
    assert np.all(np.isfinite(o))
    raw = a0[None].astype(np.float64) + np.arange(n)[:, None] * da.astype(np.float64)
    lens = np.linalg.norm(raw, axis=1)
    nz = lens > 1e-6
    # every pixel is +-A, or zero where the raw lerp is zero
    assert np.allclose(o[nz], raw[nz] / lens[nz, None], atol=1e-5), o
    assert np.all(np.linalg.norm(o[~nz], axis=1) < 1e-6)


@pytest.mark.parametrize("deg,tol", [(179.5, 1e-5), (179.9, 5e-5)])
def test_binary_near_antiparallel_segment_is_unit(deg, tol):
    """Near 180° 2 + 2cos θ cancels in float32 (at 179.5° it is 7.6e-5 with an error of ~2.4e-7, which would
    put d_1, and the midpoint's length, off by ~1.5e-3); d_1 is taken as |A + B| there. What remains is the
    bisector's own conditioning, rounding / |A + B| (2e-5 at 179.9°), so the bound is looser there."""
    th = np.radians(deg)
    p = unit(np.cross(A, [1.0, 0.0, 0.0]))
    nb = np.cos(th) * A + np.sin(th) * p
    for n in (3, 5, 17):
        a0, da = span_inputs(A, nb, n)
        for k in (1, 2, 4):
            for divisor in ("per-point", "shared"):
                o = run("binary", n, a0, da, k=k, tail="exact", divisor=divisor)
                assert np.abs(np.linalg.norm(o, axis=1) - 1).max() < tol


def test_equal_angle_long_span_small_angle():
    """2000 px at 1e-4 rad/px in one segment (k=0): the difference form keeps to slerp within 0.05°."""
    n = 2000
    th = 1e-4 * (n - 1)
    p = unit(np.cross(A, [0.0, 1.0, 0.0]))
    nb = np.cos(th) * A + np.sin(th) * p
    a0, da = span_inputs(A, nb, n)
    o = run("equal-angle", n, a0, da, k=0)
    end = a0.astype(np.float64) + (n - 1) * da.astype(np.float64)
    ref = slerp64(a0, end, np.arange(n) / (n - 1))
    err = np.degrees(angle(o, ref))
    print(f"equal-angle 2000 px: max {err.max():.2e} deg, |len-1| max "
          f"{np.abs(np.linalg.norm(o, axis=1) - 1).max():.2e}")
    assert err.max() < 0.05
    assert np.abs(np.linalg.norm(o, axis=1) - 1).max() < 1e-4


def test_several_vectors():
    """nvec = 3: each vector is interpolated independently, as if alone."""
    n = 23
    rng = np.random.default_rng(5)
    ends = [unit(rng.normal(size=3)) for _ in range(6)]
    a0 = np.concatenate([ends[0], ends[1], ends[2]]).astype(np.float32)
    da = ((np.concatenate([ends[3], ends[4], ends[5]]) - a0) / (n - 1)).astype(np.float32)
    for name, fn, spec in (("binary", fill_binary, "binary:k=3"), ("slerp", fill_slerp, "slerp"),
                           ("equal-angle", fill_equal_angle, "equal-angle:k=2")):
        out = np.zeros((9, 1, n), np.float32)
        tmp = np.zeros((9, 1, n + 1026), np.float32)
        for c in (0, 3, 6):  # one vector per call, as the batch loop of spans.batch calls it
            fn(n, a0, da, c, out, 0, 0, tmp, parse_method(spec).iparams)
        for j in range(3):
            kw = {"binary": {"k": 3}, "slerp": {}, "equal-angle": {"k": 2}}[name]
            one = run(name, n, a0[3 * j:3 * j + 3], da[3 * j:3 * j + 3], **kw)
            assert np.array_equal(out[3 * j:3 * j + 3, 0].T, one)


# ----------------------------------------------------------------------------- counting path

_UNCOMPILED = textwrap.dedent("""
    import json, sys
    import numpy as np
    from shadelab.spans.binary import fill_binary
    from shadelab.spans.slerp import fill_slerp
    from shadelab.spans.equal_angle import fill_equal_angle
    from shadelab import _jit
    n = 11
    a0 = np.array([0.3, 0.5, 0.8], np.float32)
    da = np.array([0.03, -0.07, -0.01], np.float32)
    res = {}
    stages = set()
    orig_push = _jit.STAGE_STACK.append
    for obj in (False, True):
        for name in ("b-ext", "b-exact-shared", "slerp", "ea"):
            A0 = a0.astype(object) if obj else a0
            DA = da.astype(object) if obj else da
            if obj:
                A0 = np.array([np.float32(v) for v in a0], object)
                DA = np.array([np.float32(v) for v in da], object)
            out = np.zeros((3, 1, n), object if obj else np.float32)
            tmp = np.zeros((3, 1, n + 1026), object if obj else np.float32)
            P = lambda *v: np.array(list(v) + [0] * (4 - len(v)), np.int64)  # noqa: E731
            if name == "b-ext":
                fill_binary(n, A0, DA, 0, out, 0, 0, tmp, P(2, 0, 0))
            elif name == "b-exact-shared":
                fill_binary(n, A0, DA, 0, out, 0, 0, tmp, P(2, 1, 1))
            elif name == "slerp":
                fill_slerp(n, A0, DA, 0, out, 0, 0, tmp, P())
            else:
                fill_equal_angle(n, A0, DA, 0, out, 0, 0, tmp, P(2))
            if obj:
                assert all(type(v) is np.float32 for v in out.ravel()), set(type(v) for v in out.ravel())
            res[name + ("-obj" if obj else "")] = np.asarray(out, np.float64).ravel().tolist()
    json.dump(res, sys.stdout)
""")


def test_uncompiled_counting_path_matches_compiled():
    """The same source run uncompiled (NUMBA_DISABLE_JIT=1, SHADELAB_COUNTING=1), on float32 arrays and on
    object arrays of np.float32 scalars (as a counting number type sees it), stays float32 and matches."""
    import json

    env = dict(os.environ, NUMBA_DISABLE_JIT="1", SHADELAB_COUNTING="1")
    r = subprocess.run([sys.executable, "-c", _UNCOMPILED], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    n = 11
    a0 = np.array([0.3, 0.5, 0.8], np.float32)
    da = np.array([0.03, -0.07, -0.01], np.float32)
    comp = {"b-ext": run("binary", n, a0, da, k=2), "b-exact-shared":
            run("binary", n, a0, da, k=2, tail="exact", divisor="shared"),
            "slerp": run("slerp", n, a0, da), "ea": run("equal-angle", n, a0, da, k=2)}
    for name, o in comp.items():
        for suffix in ("", "-obj"):
            u = np.asarray(res[name + suffix]).reshape(3, n).T
            assert np.abs(u - o).max() < 1e-6, (name, suffix)


# ----------------------------------------------------------------------------- rendering

def _sphere_scene():
    path = mesh_path("sphere/sphere-cylcoords-1k.obj")
    from shadelab.scene import Scene

    return Scene.from_dict({
        "version": 1, "mesh": {"path": str(path)},
        "camera": {"eye": [0, 0, 350], "target": [0, 0, 0], "near": 1.0, "far": 1000.0},
        "image": {"width": 256, "height": 256},
        "lights": [{"type": "point", "position": [200, 300, 400]}],
        "material": {"color": [0.8, 0.35, 0.2], "ka": 0.1, "kd": 0.7, "ks": 0.5, "shininess": 40.0},
    })


def test_render_sphere_binary_exact_close_to_phong_gouraud_worse():
    from shadelab.metrics import compare
    from shadelab.renderer import render

    scene = _sphere_scene()
    ref = render(scene, "phong")
    res = {}
    for m in ("binary:k=1,tail=exact", "binary:k=2,tail=exact", "binary:k=3,tail=exact",
              "binary:k=3,tail=exact,divisor=shared", "binary:k=2", "slerp", "equal-angle", "gouraud"):
        res[m] = compare(render(scene, m), ref)
        r = res[m]
        print(f"{m:40s} lvl max {r['level_max']:3d} mean {r['level_mean']:.4f} >1 {r['frac_over_1']:.5f} "
              f"psnr {r['psnr_db']:.2f} ang max {r['angle_max_deg']}")
    for m in ("binary:k=1,tail=exact", "binary:k=2,tail=exact", "binary:k=3,tail=exact",
              "binary:k=3,tail=exact,divisor=shared"):
        r = res[m]
        assert r["coverage_mismatch"] == 0 and r["pixels"] > 30000
        assert r["level_max"] <= 2
        assert r["frac_over_1"] <= 0.001
    # measured (256x256, this scene): gouraud level max 47, mean 2.05, 24.9 % of pixels off by > 1 level;
    # binary exact k <= 3: level max 1, mean <= 0.004, no pixel off by > 1 level
    g = res["gouraud"]
    b = res["binary:k=3,tail=exact"]
    assert g["angle_max_deg"] is None
    assert b["angle_max_deg"] is not None and b["angle_max_deg"] < 0.5
    assert g["level_max"] >= 10 * max(b["level_max"], 1)
    assert g["frac_over_1"] >= 0.1
    assert g["level_mean"] >= 50 * b["level_mean"]


# ----------------------------------------------------------------------------- phong's batch layout

@pytest.mark.parametrize("nvec", [1, 2, 3, 4, 7])  # one vector; in threes and one by one (spans.dispatch)
def test_phong_batch_writes_every_span_exactly(nvec):
    """`phong` through the batch call the renderer makes: spans of 1..80 pixels (both the 8-pixel chunk
    path, up to spans.phong.LONG, and the plain loop beyond) laid end to end in one row, in x order, so
    each span's overshoot lands on the next span's pixels: every pixel must still be its own span's
    a0 + i*da (to float32 rounding: the compiled code fuses the multiply-add), and nothing may be written
    more than OVERSHOOT past the last span."""
    from shadelab.shading.stage import OVERSHOOT
    from shadelab.spans.batch import Scratch, SpanBatch
    from shadelab.spans.dispatch import fill_spans
    from shadelab.spans.phong import LONG

    rng = np.random.default_rng(3)
    ns = np.concatenate([np.arange(1, 81), rng.integers(1, 2 * LONG, 40)]).astype(np.int64)
    rng.shuffle(ns)
    xs = np.concatenate([[0], np.cumsum(ns)[:-1]]).astype(np.int64)
    rows = np.zeros_like(ns)
    C = 3 * nvec
    A0 = rng.normal(size=(len(ns), C)).astype(np.float32)
    DA = (rng.normal(size=(len(ns), C)) * 0.05).astype(np.float32)
    total = int(ns.sum())
    out = np.full((C, 1, total + OVERSHOOT + 4), np.nan, np.float32)
    scratch = Scratch(np.zeros((C, 1, 2), np.float32), np.zeros(C, np.float32), np.zeros(C, np.float32))
    fill_spans("phong", METHODS["phong"].encode({}), SpanBatch(len(ns), ns, xs, rows, A0, DA),
               nvec, out, scratch)
    want = np.empty((C, total))
    scale = np.empty((C, total))
    for s, (n, x) in enumerate(zip(ns, xs)):
        i = np.arange(n, dtype=np.float64)
        a, d = A0[s].astype(np.float64)[:, None], DA[s].astype(np.float64)[:, None]
        want[:, x:x + n] = a + i[None, :] * d
        scale[:, x:x + n] = np.abs(a) + i[None, :] * np.abs(d)
    # a neighbour's value would be off by far more than two float32 roundings
    assert (np.abs(out[:, 0, :total] - want) <= 1.2e-7 * scale + 1e-30).all()
    assert np.isnan(out[:, 0, total + OVERSHOOT:]).all()
