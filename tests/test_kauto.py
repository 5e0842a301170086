"""`binary:k=auto,budget=B` (spans/bound.py): the error bound holds against float64 over random spans,
angles and lengths; the kernels' choice keeps every span within the budget, in both tail rules and both
layouts; its counts are exact; bad budgets are refused with one line."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shadelab.errors import MethodSpecError
from shadelab.ops import count_many
from shadelab.ops.counting import default_inputs
from shadelab.spans.binary import auto_counts
from shadelab.spans.bound import (budget_limit, choose_all, choose_all_walk, chosen_k64, curvature_max64, k_cap,
                                 segment_bound)
from shadelab.spans.registry import parse_method

from test_binary_soa import fill


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _angle(u, v):
    """Angle between the rows of u and v (float64, radians)."""
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, axis=-1))


def _span(seed, angle, ratio, n):
    """Span end vectors a, b = a + (n - 1) d: angle `angle` (degrees) between them, |b| / |a| = ratio."""
    rng = np.random.default_rng(seed)
    a = _unit(rng.normal(size=3)) * rng.uniform(0.2, 3.0)
    axis = _unit(np.cross(a, rng.normal(size=3)))
    t = math.radians(angle)
    ua = _unit(a)
    b = (ua * math.cos(t) + np.cross(axis, ua) * math.sin(t)) * np.linalg.norm(a) * ratio
    return a, (b - a) / max(n - 1, 1)


def _binary64(a, d, n, k, exact):
    """binary's points in exact arithmetic (float64): segment ends Phong, interiors slerp between them."""
    S, last = 1 << k, n - 1
    out = np.empty((n, 3))
    L0 = 0
    while L0 < last:
        size = S
        if exact and L0 + S > last:
            size = 1 << ((last - L0).bit_length() - 1)
        A, B = _unit(a + L0 * d), _unit(a + (L0 + size) * d)
        phi = _angle(A, B)
        for i in range(0, min(size, last - L0) + 1):
            t = i / size
            w = (math.sin((1 - t) * phi) * A + math.sin(t * phi) * B) / math.sin(phi) if phi > 1e-12 else A
            out[L0 + i] = _unit(w)
        L0 += size
    out[0] = _unit(a)
    return out


@settings(max_examples=300, deadline=None)
@given(n=st.integers(3, 600), k=st.integers(1, 10), exact=st.booleans(), angle=st.floats(0.01, 150.0),
       ratio=st.floats(0.3, 3.0), seed=st.integers(0, 2**16))
def test_bound_holds_in_float64(n, k, exact, angle, ratio, seed):
    """The error of bisection against exact Phong never exceeds S^2 / 8 max|psi''| (docs/methods.md)."""
    a, d = _span(seed, angle, ratio, n)
    if not exact:  # the extended segment reaches past the span: the bound is taken over 2 (n - 1)
        k = min(k, k_cap(n, False))
    X = (n - 1) if exact else 2 * (n - 1)
    bound = segment_bound(1 << k, curvature_max64(a, d, X))
    phong = _unit(a + np.arange(n)[:, None] * d)
    err = _angle(_binary64(a, d, n, k, exact), phong).max()
    assert err <= bound * (1 + 1e-9) + 1e-12, (err, bound)


def test_bound_is_tight_where_it_matters():
    """Not a vacuous bound: on a span of equal end lengths (the cubic case) the worst pixel error is more
    than a third of it."""
    a, d = _span(1, 20.0, 1.0, 257)
    M = curvature_max64(a, d, 256)
    for k in (3, 5, 7):
        err = _angle(_binary64(a, d, 257, k, True), _unit(a + np.arange(257)[:, None] * d)).max()
        assert segment_bound(1 << k, M) / 3 < err <= segment_bound(1 << k, M)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 300), exact=st.booleans(), soa=st.booleans(), angle=st.floats(0.0, 120.0),
       ratio=st.floats(0.5, 2.0), seed=st.integers(0, 2**16), budget=st.sampled_from([0.01, 0.1, 1.0, 5.0]))
def test_kernels_stay_within_the_budget(n, exact, soa, angle, ratio, seed, budget):
    """The compiled kernels' pixels against float64 Phong: within the budget (+ float32 rounding)."""
    a, d = _span(seed, angle, ratio, n)
    spec = (f"binary:k=auto,budget={budget},tail={'exact' if exact else 'extend'}"
            + (",layout=soa" if soa else ""))
    out = fill(spec, [n], a[None], d[None])
    phong = _unit(a.astype(np.float32).astype(np.float64)
                  + np.arange(n)[:, None] * d.astype(np.float32).astype(np.float64))
    got = out[:3, 0, :n].T.astype(np.float64)
    assert np.degrees(_angle(got, phong).max()) <= budget + 2e-3


def _choose(spec, ns, A0, DA, nvec=1):
    ms = parse_method(spec)
    ks = np.zeros(len(ns), np.int64)
    C = A0.shape[1]
    choose_all(len(ns), np.asarray(ns, np.int64), np.ascontiguousarray(A0, np.float32),
               np.ascontiguousarray(DA, np.float32), nvec, ms.params["tail"] == "exact",
               budget_limit(ms.params["budget"]), np.zeros(C, np.float32), np.zeros(C, np.float32), ks)
    return ks


def test_k_follows_the_density_of_the_grid():
    """The same end vectors over more pixels get a larger k; a smaller budget a smaller one."""
    a, d = _span(3, 10.0, 1.0, 2)
    ks = [int(_choose("binary:k=auto,tail=exact", [n], a[None], (d / (n - 1))[None])[0]) for n in (17, 65, 257, 1025)]
    assert ks == sorted(ks) and ks[-1] > ks[0], ks
    lo = _choose("binary:k=auto,budget=0.01,tail=exact", [257], a[None], (d / 256)[None])[0]
    assert lo < ks[2]


def test_the_largest_bound_of_the_vectors_decides():
    """N, L, V: k is the smallest of the three vectors' own choices."""
    rng = np.random.default_rng(5)
    n = 129
    parts = [_span(int(s), float(t), 1.0, n) for s, t in zip(rng.integers(0, 1000, 3), (2.0, 40.0, 10.0))]
    A0 = np.concatenate([p[0] for p in parts])[None]
    DA = np.concatenate([p[1] for p in parts])[None]
    own = [int(_choose("binary:k=auto", [n], p[0][None], p[1][None])[0]) for p in parts]
    assert int(_choose("binary:k=auto", [n], A0, DA, nvec=3)[0]) == min(own) < max(own)


def _peaks(X, a0, da, exact):
    """1 where the span's N takes curvature_room's peak case (the kernels' own test), else 0."""
    from shadelab.spans.bound import peaks_all

    out = np.zeros(1, np.int64)
    peaks_all(1, np.array([X], np.int64), np.ascontiguousarray(a0[None, :3], np.float32),
              np.ascontiguousarray(da[None, :3], np.float32), 1, exact, out)
    return int(out[0])


def test_choice_count_forms_of_both_cases():
    """curvature_room counted (the counter's own run, in a subprocess) on a vector in each case: a span whose
    line passes near the origin (the peak on it) and an ordinary one (the ends), against CHOICE_PEAK and
    CHOICE_ENDS; and what peaks_all says of them."""
    import json as _json
    import os
    import subprocess
    import sys

    from shadelab.spans.bound import CHOICE_ENDS, CHOICE_PEAK, peaks_all

    cases = {"peak": ([1.0, 0.2, 0.0], [-0.1, 0.0, 0.0]), "ends": ([0.3, 0.5, 0.8], [0.01, -0.02, 0.005])}
    code = ("import json; from shadelab import _jit; from shadelab.ops import counting as c; "
            "c._STACK = _jit.STAGE_STACK; c.install_counting_numpy(); from shadelab.spans import bound; out = {}\n"
            f"for name, (a, d) in {cases!r}.items():\n"
            "    c.COUNTS.clear(); bound.curvature_room(*[c.Counted(v) for v in a + d], c.Counted(20.0), "
            "c.Counted(0.0002))\n"
            "    out[name] = dict(c.COUNTS['normalize'])\n"
            "print(json.dumps(out))")
    env = {**os.environ, "SHADELAB_COUNTING": "1", "NUMBA_DISABLE_JIT": "1"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    got = _json.loads(r.stdout)
    for name, form in (("peak", CHOICE_PEAK), ("ends", CHOICE_ENDS)):
        assert got[name] == {o: v for o, v in form.items() if v}, (name, got[name])
    peaks = np.zeros(2, np.int64)
    A0 = np.array([cases["peak"][0], cases["ends"][0]], np.float32)
    DA = np.array([cases["peak"][1], cases["ends"][1]], np.float32)
    peaks_all(2, np.array([21, 21], np.int64), A0, DA, 1, True, peaks)
    assert peaks.tolist() == [1, 0]


def test_auto_counts_are_exact():
    """The counted kernels against the closed form at the k the kernel chooses (N), spans 1..300."""
    specs = ("binary:k=auto", "binary:k=auto,tail=exact", "binary:k=auto,budget=0.01",
             "binary:k=auto,budget=5,divisor=shared")
    Xs = list(range(1, 40)) + [64, 65, 100, 129, 300]
    jobs = [(s, X, "N") for s in specs for X in Xs]
    res = count_many(jobs, stages=("interpolate", "normalize"))
    seen = set()
    for (s, X, _), r in zip(jobs, res):
        ms = parse_method(s)
        exact = ms.params["tail"] == "exact"
        a0, da = default_inputs(X, 1)
        kk = int(_choose(s, [X], a0[None, :3], da[None, :3])[0])
        seen.add(kk)
        ip, nm = auto_counts(X, ms.params, kk, _peaks(X, a0, da, exact))
        for stage, f in (("interpolate", ip), ("normalize", nm)):
            assert {o: v for o, v in f.items() if v} == {o: v for o, v in r[stage].items() if v}, (s, X, stage)
    assert len(seen) >= 4  # the workloads reach several k


@pytest.mark.parametrize("spec, needle", [
    ("binary:k=auto,budget=0", "budget must be a number in (0, 90], got 0"),
    ("binary:k=auto,budget=-1", "budget must be a number in (0, 90]"),
    ("binary:k=auto,budget=nan", "budget must be a number in (0, 90], got nan"),
    ("binary:k=auto,budget=91", "budget must be a number in (0, 90], got 91"),
    ("binary:k=auto,budget=lots", "budget must be a number"),
    ("binary:k=2,budget=0.5", "budget applies only with k=auto; with k=2 it has no effect"),
    ("binary:budget=0.5", "budget applies only with k=auto"),
    ("binary:k=automatic", "k must be an integer or auto"),
    ("equal-angle:k=auto,budget=0", "equal-angle: budget must be a number in (0, 90], got 0"),
    ("equal-angle:k=auto,budget=nan", "budget must be a number in (0, 90], got nan"),
    ("equal-angle:k=auto,budget=lots", "budget must be a number"),
    ("equal-angle:k=3,budget=0.5", "budget applies only with k=auto; with k=3 it has no effect"),
    ("equal-angle:budget=0.5", "budget applies only with k=auto"),
    ("equal-angle:k=automatic", "equal-angle: k must be an integer or auto"),
    ("equal-angle:k=11", "equal-angle: k must be in 0..10, got 11"),
])
def test_bad_budgets_are_one_line(spec, needle):
    with pytest.raises(MethodSpecError, match=None) as e:
        parse_method(spec)
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_spec_strings_round_trip():
    for text in ("binary:k=auto", "binary:k=auto,budget=0.37,tail=exact,layout=soa", "binary:k=3",
                 "equal-angle:k=auto", "equal-angle:k=auto,budget=2.5", "equal-angle:k=0"):
        s = parse_method(text)
        assert parse_method(str(s)) == s
    assert "budget" not in str(parse_method("binary:k=3"))
    assert parse_method("binary:k=3").params["budget"] is None


def test_every_shared_mesh_within_the_budget(shared_meshes):
    """Every shared mesh (framed: N, L, V interpolated) at 256..2048 px, binary:k=auto at two budgets (one per
    tail rule) and equal-angle:k=auto at two: the largest normal-angle error against phong is within the budget. One renderer per mesh and
    size, its frames drawn into the same buffers."""
    import shadelab
    from shadelab.mesh import load_mesh_file
    from shadelab.renderer import Renderer
    from shadelab.scene import Scene
    from shadelab.scene.framing import framed_scene_dict
    from shadelab.spans.binary import DEFAULT_BUDGET
    from shadelab.sweep.plan import find_meshes

    paths = find_meshes([str(shared_meshes)])
    assert len(paths) >= 8
    worst = {}
    for path in paths:
        mesh = load_mesh_file(path, "auto")
        for size in (256, 512, 1024, 2048):
            sc = Scene.from_dict(framed_scene_dict(path, size, size, mesh.bounds()))
            with Renderer(sc, mesh=mesh) as r:
                ref = r.render("phong")
                for spec, budget in (("binary:k=auto", DEFAULT_BUDGET), ("binary:k=auto,budget=1,tail=exact", 1.0),
                                     ("equal-angle:k=auto", DEFAULT_BUDGET), ("equal-angle:k=auto,budget=1", 1.0)):
                    c = shadelab.compare(r.render(spec), ref)
                    worst[path.parent.name, size, spec] = c["angle_max_deg"]
                    assert c["angle_max_deg"] <= budget, (path.name, size, spec, c["angle_max_deg"])
    assert max(worst.values()) > 0  # the frames differ from phong: the comparison measured something


def _choose_both(ns, A0, DA, nvec, exact, lim):
    out = []
    for fn in (choose_all, choose_all_walk):
        ks = np.zeros(len(ns), np.int64)
        z = np.zeros(A0.shape[1], np.float32)
        fn(len(ns), ns, A0, DA, nvec, exact, lim, z, z.copy(), ks)
        out.append(ks)
    return out


def test_k_cap_is_the_old_loop():
    """k_cap from the exponent bits against the loop it replaced, every span length to 5000."""
    for n in range(3, 5000):
        last = n - 1
        a = b = 0
        while (2 << a) <= last and a < 10:
            a += 1
        while (1 << b) < last and b < 10:
            b += 1
        assert (k_cap(n, True), k_cap(n, False)) == (a, b), n


def test_closed_form_choice_over_recorded_spans(shared_meshes, request):
    """The closed-form choice (bits of the squared bound, `bound.choose_k`) on every span that frames of every
    shared mesh at 256..2048 px hand their method (recorded: benchmarks/kauto_record.py), N alone and all the
    frame's vectors, both tails, budgets 0.01, 0.1 and 1: k is the float64 choice on every span. Against the
    walk it replaced (`choose_k_walk`): the same k, or a larger one only where the float64 bound holds at it,
    or a smaller one only where the walk's k broke the float64 bound."""
    import sys
    from pathlib import Path

    from shadelab.mesh import load_mesh_file
    from shadelab.renderer import Renderer
    from shadelab.scene import Scene
    from shadelab.scene.framing import framed_scene_dict
    from shadelab.spans.registry import METHODS, unregister
    from shadelab.sweep.plan import find_meshes

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from kauto_record import record

    request.addfinalizer(lambda: METHODS.get("record-spans") and unregister("record-spans"))  # no other test sees it

    seen, spans, differ = set(), 0, 0
    for path in find_meshes([str(shared_meshes)]):
        mesh = load_mesh_file(path, "auto")
        for size in (256, 512, 1024, 2048):
            sc = Scene.from_dict(framed_scene_dict(path, size, size, mesh.bounds()))
            with Renderer(sc, mesh=mesh, threads=1) as r:
                _, ns, A0, DA = record(r)
            spans += len(ns)
            for nvec in sorted({1, A0.shape[1] // 3}):
                for exact in (True, False):
                    for budget in (0.01, 0.1, 1.0):
                        lim = budget_limit(budget)
                        new, walk = _choose_both(ns, A0, DA, nvec, exact, lim)
                        ref, M = chosen_k64(ns, A0, DA, nvec, exact, lim)
                        where = (path.parent.name, size, nvec, exact, budget)
                        assert (new == ref).all(), (where, np.nonzero(new != ref)[0][:5])
                        with np.errstate(all="ignore"):
                            up, down = new > walk, new < walk
                            assert (4.0 ** new[up] * M[up] <= lim).all(), where
                            assert (4.0 ** walk[down] * M[down] > lim).all(), where
                        differ += int((new != walk).sum())
                        seen |= set(new.tolist())
    assert spans > 10 ** 6 and seen >= set(range(8)), (spans, seen)


def _run_cli(*args, cwd=None):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "shadelab", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=600)


@pytest.mark.parametrize("args, needle", [
    (["render", "-m", "binary:k=auto,budget=0", "-o", "x.png"], "binary: budget must be a number in (0, 90], got 0"),
    (["render", "-m", "binary:k=auto,budget=nan", "-o", "x.png"], "budget must be a number in (0, 90], got nan"),
    (["render", "-m", "binary:k=3,budget=0.5", "-o", "x.png"], "budget applies only with k=auto"),
    (["compare", "--methods", "phong,binary:k=auto,budget=-2", "-o", "cmp"], "budget must be a number"),
    (["animate", "-m", "phong,binary:k=auto,budget=95", "-o", "x.mp4"], "got 95"),
    (["ops", "-m", "binary:k=auto,budget=0"], "budget must be a number"),
    (["render", "-m", "equal-angle:k=auto,budget=0", "-o", "x.png"], "equal-angle: budget must be a number in (0, 90]"),
    (["compare", "--methods", "phong,equal-angle:k=2,budget=1", "-o", "cmp"], "budget applies only with k=auto"),
    (["ops", "-m", "equal-angle:k=autom"], "equal-angle: k must be an integer or auto"),
    (["sweep", "{cube}", "-m", "phong;equal-angle:k=auto,budget=95"], "equal-angle: budget must be a number in (0, 90], got 95"),
    (["sweep", "{cube}", "-m", "equal-angle:k=auto;equal-angle:k=2,budget=1"], "budget applies only with k=auto"),
])
def test_cli_bad_budget_exit_2_with_one_line(args, needle, tmp_path):
    from shadelab.paths import meshes_dir

    r = _run_cli(*[a.format(cube=meshes_dir() / "cube" / "cube.obj") for a in args], cwd=tmp_path)
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shadelab: error: ") and needle in lines[0], r.stderr
    assert not list(tmp_path.iterdir())  # refused before anything was written


def test_ops_reports_counts_and_the_histogram_of_k():
    """`shadelab ops -m binary:k=auto` on the seeded workload: counts from the run and the k chosen."""
    import json as _json

    from shadelab.ops.claims import k_histogram

    r = _run_cli("ops", "-m", "binary:k=auto", "-m", "binary:k=2", "--triangle-pixels", "400", "--json")
    assert r.returncode == 0, r.stderr
    rows = _json.loads(r.stdout)
    auto = [x for x in rows if x["method"] == "binary:k=auto"]
    assert auto and all(x["k_histogram"] == {str(k): v for k, v in k_histogram(
        "binary:k=auto", "N", pixels=400).items()} for x in auto)
    assert sum(auto[0]["k_histogram"].values()) > 1000 and len(auto[0]["k_histogram"]) >= 2
    assert not any("k_histogram" in x for x in rows if x["method"] == "binary:k=2")
    t = _run_cli("ops", "-m", "binary:k=auto", "--triangle-pixels", "400")
    assert t.returncode == 0 and "k chosen per span (spans): k=" in t.stdout, t.stdout


def test_compare_and_animate_take_k_auto(tmp_path):
    """compare (metrics.json) and animate (its temporal error) with k=auto beside phong."""
    import json as _json

    import shadelab
    from shadelab.report import compare_methods

    scene = shadelab.default_scene().with_image_size(96, 96)
    cmp = compare_methods(scene, "phong,binary:k=auto,binary:k=auto,budget=2,tail=exact", reference="phong",
                          progress=False)
    cmp.to_html(tmp_path / "c")
    data = _json.loads((tmp_path / "c" / "metrics.json").read_text())
    specs = list(data["methods"])
    auto = [s for s in specs if s.startswith("binary:k=auto")]
    assert len(auto) == 2 and any("budget=2" in s for s in auto)
    for s in auto:
        assert data["methods"][s]["angle_max_deg"] <= (2.0 if "budget=2" in s else 0.1)
    anim = shadelab.animate(scene, "phong,binary:k=auto", frames=6, motion="light", degrees=60)
    m = anim.metrics["methods"] if "methods" in anim.metrics else anim.metrics
    key = next(k for k in m if str(k).startswith("binary:k=auto"))
    assert m[key]["temporal_mean"] is not None and m[key]["pops"] == 0


def test_equal_angle_auto_counts_are_exact():
    """equal-angle:k=auto: the counted kernels against equal_angle.auto_counts at the period the kernel
    chooses (N), spans 1..300, two budgets; the choice reaches several periods."""
    from shadelab.spans.bound import chosen_k
    from shadelab.spans.equal_angle import auto_counts as ea_auto_counts

    specs = ("equal-angle:k=auto", "equal-angle:k=auto,budget=0.01", "equal-angle:k=auto,budget=5")
    Xs = list(range(1, 40)) + [64, 65, 100, 129, 300]
    jobs = [(s, X, "N") for s in specs for X in Xs]
    res = count_many(jobs, stages=("interpolate", "normalize"))
    seen = set()
    for (s, X, _), r in zip(jobs, res):
        a0, da = default_inputs(X, 1)
        kk = int(chosen_k(s, [X], a0[None, :3], da[None, :3])[0, 0])
        seen.add(kk)
        ip, nm = ea_auto_counts(X, parse_method(s).params, kk, _peaks(X, a0, da, True))
        for stage, f in (("interpolate", ip), ("normalize", nm)):
            assert {o: v for o, v in f.items() if v} == {o: v for o, v in r[stage].items() if v}, (s, X, stage)
    assert len(seen) >= 4, seen


def test_equal_angle_fixed_counts_unchanged():
    """The fixed periods' closed form (now through _period_counts) against the counted kernels."""
    from shadelab.spans.equal_angle import counts as ea_counts

    specs = ("equal-angle", "equal-angle:k=1", "equal-angle:k=3")
    Xs = (1, 2, 3, 7, 8, 9, 33, 100)
    res = count_many([(s, X, "N") for s in specs for X in Xs], stages=("interpolate", "normalize"))
    for (s, X), r in zip([(s, X) for s in specs for X in Xs], res):
        ip, nm = ea_counts(X, parse_method(s).params)
        for stage, f in (("interpolate", ip), ("normalize", nm)):
            assert {o: v for o, v in f.items() if v} == {o: v for o, v in r[stage].items() if v}, (s, X, stage)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 300), angle=st.floats(0.0, 120.0), ratio=st.floats(0.5, 2.0), seed=st.integers(0, 2**16),
       budget=st.sampled_from([0.01, 0.1, 1.0, 5.0]))
def test_equal_angle_kernels_stay_within_the_budget(n, angle, ratio, seed, budget):
    """equal-angle:k=auto's compiled pixels against float64 Phong: within the budget (+ float32 rounding)."""
    a, d = _span(seed, angle, ratio, n)
    out = fill(f"equal-angle:k=auto,budget={budget}", [n], a[None], d[None])
    phong = _unit(a.astype(np.float32).astype(np.float64)
                  + np.arange(n)[:, None] * d.astype(np.float32).astype(np.float64))
    got = out[:3, 0, :n].T.astype(np.float64)
    assert np.degrees(_angle(got, phong).max()) <= budget + 2e-3


def test_equal_angle_period_is_the_bound_over_the_span():
    """The period chosen per vector: the largest k <= ceil(log2(n - 1)) (a period of n - 1 or more is the
    whole span) with 4^k M <= 8 B, M over the span only (every segment lies in it), in float64; each vector
    its own period."""
    from shadelab.spans.bound import chosen_k

    rng = np.random.default_rng(7)
    lim = budget_limit(0.1)
    seen = set()
    for n in (3, 4, 9, 17, 100, 257, 1000, 3000):
        for _ in range(20):
            parts = [_span(int(s), float(t), float(q), n) for s, t, q in
                     zip(rng.integers(0, 2**16, 3), rng.uniform(0.1, 60, 3), rng.uniform(0.5, 2, 3))]
            A0 = np.concatenate([p[0] for p in parts])[None].astype(np.float32)
            DA = np.concatenate([p[1] for p in parts])[None].astype(np.float32)
            ks = chosen_k("equal-angle:k=auto", [n], A0, DA, 3)[0]
            for j in range(3):
                _, M = chosen_k64([n], A0[:, 3 * j:3 * j + 3], DA[:, 3 * j:3 * j + 3], 1, True, lim)
                want = 0
                while want < k_cap(n, False) and M[0] * 4.0 ** (want + 1) <= lim:
                    want += 1
                assert ks[j] == want, (n, j, ks[j], want)
            seen |= set(ks.tolist())
    assert len(seen) >= 6, seen


def test_ops_reports_equal_angle_histogram():
    """`shadelab ops -m equal-angle:k=auto`: counts from the run, the histogram of the periods chosen."""
    import json as _json

    from shadelab.ops.claims import k_histogram

    r = _run_cli("ops", "-m", "equal-angle:k=auto", "--triangle-pixels", "400", "--json")
    assert r.returncode == 0, r.stderr
    rows = _json.loads(r.stdout)
    want = {str(k): v for k, v in k_histogram("equal-angle:k=auto", "N", pixels=400).items()}
    assert rows and all(x["k_histogram"] == want for x in rows)
    assert sum(want.values()) > 1000 and len(want) >= 2
    t = _run_cli("ops", "-m", "equal-angle:k=auto", "--span", "64", "--vectors", "NLV")
    assert t.returncode == 0 and "k chosen per span and vector (span vectors): k=" in t.stdout, t.stdout + t.stderr


def test_equal_angle_auto_in_compare_sweep_columns_and_viewer_fields(tmp_path):
    """compare (metrics.json) with equal-angle:k=auto beside phong within its budgets; the sweep's method
    columns (param_k null for the word, param_budget) and the viewer's parameter fields (the registry's
    methods table: the word auto, budget only with k=auto) come from the declaration."""
    import json as _json

    import shadelab
    from shadelab.report import compare_methods
    from shadelab.spans.registry import methods_table
    from shadelab.sweep.schema import method_columns, param_columns

    scene = shadelab.default_scene().with_image_size(96, 96)
    cmp = compare_methods(scene, "phong,equal-angle:k=auto,equal-angle:k=auto,budget=2", reference="phong",
                          progress=False)
    cmp.to_html(tmp_path / "c")
    data = _json.loads((tmp_path / "c" / "metrics.json").read_text())
    auto = [s for s in data["methods"] if s.startswith("equal-angle:k=auto")]
    assert len(auto) == 2
    for s in auto:
        assert data["methods"][s]["angle_max_deg"] <= (2.0 if "budget=2" in s else 0.1)
    cols = method_columns("equal-angle:k=auto,budget=0.5")
    assert cols["param_k"] is None and cols["param_budget"] == 0.5 and cols["method_name"] == "equal-angle"
    assert method_columns("equal-angle:k=3")["param_budget"] is None
    assert {"param_k", "param_budget"} <= {c[0] for c in param_columns()}
    ea = next(m for m in methods_table() if m["name"] == "equal-angle")
    k, budget = ea["params"]
    assert k["words"] == ["auto"] and k["values_text"] == "0..10|auto" and k["min"] == 0
    assert budget["only_with"] == {"k": "auto"} and budget["type"] == "float"


def test_binary_reads_its_parameters_by_name():
    """The kernels' positions come from the declaration (registry.slots): every name at its place, a
    reordered declaration gives the reordered positions, an unknown name is refused."""
    from shadelab.spans import binary
    from shadelab.spans.registry import slots

    names = ("k", "tail", "divisor", "layout", "budget")
    at = (binary.K_AT, binary.TAIL_AT, binary.DIVISOR_AT, binary.LAYOUT_AT, binary.BUDGET_AT)
    assert tuple(binary.PARAMS[i].name for i in at) == names
    rev = binary.PARAMS[::-1]
    assert tuple(rev[i].name for i in slots(rev, *names)) == names
    assert binary.TAIL.choices[binary.EXACT] == "exact" and binary.LAYOUT.choices[binary.SOA] == "soa"
    with pytest.raises(MethodSpecError, match="no parameter nope"):
        slots(binary.PARAMS, "nope")
