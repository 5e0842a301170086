"""`binary:layout=soa` (spans/binary_soa.py) fills what `binary` (layout=scalar) fills, within float32
rounding: on single spans over angles, lengths, k and both tail and divisor rules (hypothesis), on batches
of many spans split over chunks of the point table, on zero and antiparallel ends, and in frames."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import shadelab
from shadelab.spans.batch import Scratch, SpanBatch
from shadelab.spans.dispatch import fill_spans
from shadelab.spans.registry import METHODS, parse_method

PAD = max(m.scratch for m in METHODS.values())
#: worst difference measured between the layouts on random batches: 7.7e-7 (FMA contraction differs)
TOL = 4e-6


def fill(spec, ns, A0, DA, nvec=1, room=None):
    """The G-buffer rows (3 nvec, spans, width + 8) that `spec` fills for spans of lengths ns, starting at
    pixel 0 of rows 0, 1, ...; `room`: the scratch row length (default: what the band kernel gives)."""
    ms = parse_method(spec)
    ns = np.asarray(ns, np.int64)
    cnt, C = len(ns), 3 * nvec
    W = int(ns.max())
    out = np.full((C, cnt, W + 8), 7.0, np.float32)
    tmp = np.zeros((C, 1, room or W + PAD + 2), np.float32)
    b = SpanBatch(cnt, ns, np.zeros(cnt, np.int64), np.arange(cnt, dtype=np.int64),
                  np.ascontiguousarray(A0, np.float32), np.ascontiguousarray(DA, np.float32))
    fill_spans(ms, ms.iparams, b, nvec, out,
               Scratch(tmp, np.zeros(C, np.float32), np.zeros(C, np.float32)))
    return out


def both(base, ns, A0, DA, **kw):
    return fill(base, ns, A0, DA, **kw), fill(base + ",layout=soa", ns, A0, DA, **kw)


def _unit(v):
    return v / np.linalg.norm(v)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 300), k=st.integers(1, 6), tail=st.sampled_from(["extend", "exact"]),
       divisor=st.sampled_from(["per-point", "shared"]), angle=st.floats(0.0, 170.0),
       seed=st.integers(0, 2**16), scale=st.floats(0.2, 5.0))
def test_soa_equals_scalar_on_one_span(n, k, tail, divisor, angle, seed, scale):
    rng = np.random.default_rng(seed)
    a = _unit(rng.normal(size=3))
    axis = _unit(np.cross(a, rng.normal(size=3)))
    t = np.radians(angle)
    b = a * np.cos(t) + np.cross(axis, a) * np.sin(t)
    A0 = (a * scale)[None]
    DA = ((b * scale * 1.3 - a * scale) / max(n - 1, 1))[None]
    s, v = both(f"binary:k={k},tail={tail},divisor={divisor}", [n], A0, DA)
    assert np.abs(s[:, 0, :n] - v[:, 0, :n]).max() <= TOL
    assert (v[:, 0, n:] == 7.0).all()  # nothing written past the span


@pytest.mark.parametrize("k", [1, 2, 3, 5])
@pytest.mark.parametrize("variant", ["tail=extend", "tail=exact,divisor=shared"])
def test_soa_equals_scalar_on_batches_over_chunks(k, variant):
    """Many spans, N+L+V, with the scratch the band kernel gives and with the least that works (a point
    table of two endpoints: every chunk one segment, every span split over chunks)."""
    rng = np.random.default_rng(k)
    ns = rng.integers(1, 120, 40)
    A0 = rng.normal(size=(40, 9))
    DA = rng.normal(size=(40, 9)) * 0.02
    base = f"binary:k={k},{variant}"
    s = fill(base, ns, A0, DA, nvec=3)
    for room in (None, 4 << k):
        v = fill(base + ",layout=soa", ns, A0, DA, nvec=3, room=room)
        for j, n in enumerate(ns):
            assert np.abs(s[:, j, :n] - v[:, j, :n]).max() <= TOL, (room, j, n)
            assert (v[:, j, n:] == 7.0).all()


@pytest.mark.parametrize("k", [1, 2, 4])
def test_soa_takes_the_scalar_fallbacks_on_zero_and_antiparallel_ends(k):
    rng = np.random.default_rng(3)
    ns = np.array([2, 5, 9, 17, 33, 64, 7])
    A0 = _unit(rng.normal(size=(7, 3)))
    DA = -2 * A0 / (ns[:, None] - 1)  # end = -start: antiparallel, and through zero at the middle
    A0[3] = 0.0                        # a zero start
    s, v = both(f"binary:k={k}", ns, A0, DA)
    for j, n in enumerate(ns):
        assert np.abs(s[:, j, :n] - v[:, j, :n]).max() <= TOL
        norms = np.linalg.norm(v[:, j, :n], axis=0)
        assert ((np.abs(norms - 1) < 1e-5) | (norms == 0)).all()  # unit, or zero where the raw vector is


def test_soa_frames_equal_scalar_frames():
    sc = shadelab.default_scene().with_image_size(160, 120)
    for base in ("binary:k=2", "binary:k=3,tail=exact,divisor=shared"):
        s = shadelab.render(sc, base)
        v = shadelab.render(sc, base + ",layout=soa")
        assert v.method == str(parse_method(base + ",layout=soa")) and v.method.endswith("layout=soa")
        assert (s.mask == v.mask).all() and s.mask.sum() > 2000
        assert np.abs(s.normal - v.normal).max() <= TOL
        assert np.abs(s.color - v.color).max() <= 1e-4
