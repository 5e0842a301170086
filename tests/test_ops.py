"""Exact op counts (shadelab.ops) against their closed forms, counting vs compiled outputs, and `shadelab ops`.

Grid: X = 1..300 for phong-scalar, phong, slerp, equal-angle (k=0) and binary (k = 1..6, the paper's
variant); binary tail=exact and divisor=shared on X = 1..300 for k = 1..3 and on the reduced set
X = 1..130 plus {255, 256, 257, 300} for k = 4..6 (every remainder mod 2^k is still covered); both together
and equal-angle:k=3 on the reduced set; binary layout=soa with every rule for k = 1..4 on X = 1..70 plus
{127, 128, 129, 255, 256, 257} — to keep the file under 90 s on 2 cores. All counts come from one batched counting run.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from shadelab.ops import count_many, count_ops, run_child
from shadelab.ops.forms import closed_form
from shadelab.spans.registry import METHODS

NORM = ("interpolate", "normalize")
FULL = list(range(1, 301))
SMALL = list(range(1, 131)) + [255, 256, 257, 300]
SOA = list(range(1, 71)) + [127, 128, 129, 255, 256, 257]


def _grid():
    g = []
    for m in METHODS:  # every registered method with its defaults: none may lack a closed form
        g += [(m, X) for X in FULL]
    g += [("equal-angle:k=3", X) for X in SMALL]
    for k in range(1, 7):
        g += [(f"binary:k={k}", X) for X in FULL]
        for var in ("tail=exact", "divisor=shared"):
            g += [(f"binary:k={k},{var}", X) for X in (FULL if k <= 3 else SMALL)]
        g += [(f"binary:k={k},tail=exact,divisor=shared", X) for X in SMALL]
    for k in range(1, 5):  # layout=soa: every rule, on spans up to 2 full chunks of small k
        for var in ("", ",tail=exact", ",divisor=shared", ",tail=exact,divisor=shared"):
            g += [(f"binary:k={k}{var},layout=soa", X) for X in SOA]
    return g


@pytest.fixture(scope="module")
def counted():
    grid = _grid()
    res = count_many([(m, X, "N") for m, X in grid], stages=NORM)
    return dict(zip(grid, res))


def test_counts_equal_closed_forms(counted):
    bad = []
    for (m, X), r in counted.items():
        f = closed_form(m, X, "N")
        for s in NORM:
            for op in set(f[s]) | set(r[s]):
                if f[s].get(op, 0) != r[s].get(op, 0):
                    bad.append((m, X, s, op, f[s].get(op, 0), r[s].get(op, 0)))
        assert "other" not in r, (m, X, r["other"])
    assert not bad, bad[:10]


def test_nlv_and_shade_closed_forms():
    jobs = [(m, X, v) for m in ("phong-scalar", "phong", "binary:k=2", "binary:k=3,tail=exact", "slerp",
                                "equal-angle:k=2", "binary:k=2,layout=soa") for X in (1, 2, 5, 17, 40) for v in ("N", "NLV")]
    for (m, X, v), r in zip(jobs, count_many(jobs)):
        f = closed_form(m, X, v)
        for s in ("interpolate", "normalize", "shade", "total"):
            assert {op: r[s].get(op, 0) for op in f[s]} == f[s], (m, X, v, s)


def test_count_ops_api_and_errors():
    r = count_ops("phong-scalar", 10)
    assert set(r) >= {"interpolate", "normalize", "shade", "total"}
    assert r["normalize"]["div"] == 30 and r["normalize"]["mul"] == 30 and r["normalize"]["sqrt"] == 10
    from shadelab.errors import MethodSpecError
    for bad in (("nope", 10, "N"), ("phong", 0, "N"), ("phong", 10**7, "N"), ("phong", 5, "NL")):
        with pytest.raises(MethodSpecError):
            count_ops(*bad)


@pytest.mark.parametrize("spec", ["phong-scalar", "phong", "binary:k=2", "binary:k=3,tail=exact",
                                  "binary:k=2,divisor=shared", "slerp", "equal-angle", "equal-angle:k=2",
                                  "binary:k=2,layout=soa", "binary:k=3,tail=exact,divisor=shared,layout=soa"])
def test_counting_mode_matches_compiled(spec):
    from shadelab.ops.counting import run_pipeline
    from shadelab.workload import span_vectors

    lengths = np.array([1, 2, 7, 23, 64])
    for vectors, nvec in (("N", 1), ("NLV", 3)):
        a0, da = span_vectors(lengths, nvec, seed=3)
        jobs = [{"spec": spec, "span": int(n), "vectors": vectors, "a0": a0[i].tolist(), "da": da[i].tolist()}
                for i, n in enumerate(lengths)]
        res = run_child({"jobs": [], "compare": jobs})["compare"]
        for i, n in enumerate(lengths):
            g, acc = run_pipeline(spec, int(n), vectors, a0=a0[i], da=da[i], counted=False)
            np.testing.assert_allclose(np.asarray(res[i]["g"]), g, atol=2e-5, err_msg=f"{spec} n={n} {vectors}")
            np.testing.assert_allclose(np.asarray(res[i]["acc"]), acc, atol=1e-4)


def _cli(args):
    from typer.testing import CliRunner

    import shadelab.cli.ops  # noqa: F401  (registers the command)
    from shadelab.cli import register_commands, app

    register_commands()  # all command groups, so `ops` is a subcommand as in the installed CLI

    return CliRunner().invoke(app, args)


def test_cli_table_json_schema():
    r = _cli(["ops", "--span", "12", "--json"])
    assert r.exit_code == 0, r.output
    rows = json.loads(r.output)
    keys = {"method", "vectors", "span_pixels", "stage", "add", "mul", "div", "sqrt", "trig"}
    assert rows and all(keys <= set(row) for row in rows)
    assert {row["stage"] for row in rows} == {"interpolate", "normalize", "shade", "total"}
    assert "phong-scalar" in {row["method"] for row in rows}
    r = _cli(["ops", "-m", "binary:k=2", "--triangle-pixels", "100", "--vectors", "NLV", "--json"])
    assert r.exit_code == 0, r.output
    assert all(keys <= set(row) for row in json.loads(r.output))


@pytest.mark.parametrize("args", [["ops", "-m", "nope"], ["ops", "--span", "0"], ["ops", "--span", "2000000"],
                                  ["ops", "--vectors", "X"], ["ops", "-m", "binary:k=99"]])
def test_cli_bad_input(args):
    r = _cli(args)
    assert r.exit_code == 2
    assert "error" in r.output and len(r.output.strip().splitlines()) == 1


def test_cli_paper_json():
    r = _cli(["ops", "--paper", "--json"])
    assert r.exit_code == 0, r.output
    claims = json.loads(r.output)
    text = " ".join(c["claim"] for c in claims)
    for needle in ("3 mul, 2 add, 1 sqrt, 3 div", "4 add, 3 div, 1 sqrt", "3(2^k − 2)", "three times",
                   "8 %", "chosen from the density of the pixel grid"):
        assert needle in text, needle
    dens = next(c for c in claims if "density of the pixel grid" in c["claim"])
    for P in (25, 100, 400, 1600, 6400):  # every density, its k, error, segment ends and times from the run
        assert f"{P} px (spans" in dens["measured"]
    assert "mean k" in dens["measured"] and "ns/px vs" in dens["measured"] and "phong-scalar at" in dens["measured"]
    for c in claims:
        assert set(c) >= {"claim", "paper", "measured", "verdict", "note"}
        assert all(c[k] not in (None, "") for k in ("claim", "paper", "measured", "verdict", "note")), c
        assert c["verdict"] in ("holds", "does not hold", "holds under stated op costs") \
            or c["verdict"].startswith("holds where "), c  # the literature's row: "holds where <cases>"
    by = {c["claim"][:20]: c for c in claims}
    assert any("3(2^k − 2)" in c["claim"] and c["verdict"] == "holds" for c in claims), by
    # the time claim twice, each side against its own kind, every k = 2 rule of the layout tried
    sides = {c["claim"].rpartition(": ")[2]: c for c in claims if c["claim"].startswith("for an average triangle")}
    assert set(sides) == {"scalar against scalar", "vectorised against vectorised"}, list(sides)
    scalar, vector = sides["scalar against scalar"]["measured"], sides["vectorised against vectorised"]["measured"]
    assert "vs phong-scalar" in scalar and "layout=soa" not in scalar and scalar.count("binary:k=2") == 4
    assert "vs phong " in vector and vector.count("layout=soa") == 4


def test_colour_methods_count_their_span_work_only():
    # gouraud per pixel: q and 3 colour lerps (4 mul + 4 add), 1 division, 3 multiplications by 1/q;
    # flat writes a constant: no arithmetic. Neither has a per-pixel normalise or shade stage.
    from shadelab.ops import count_ops

    for vectors in ("N", "NLV"):
        g = count_ops("gouraud", 10, vectors)
        assert (g["total"]["add"], g["total"]["mul"], g["total"]["div"], g["total"]["sqrt"]) == (40, 70, 10, 0)
        assert sum(count_ops("flat", 10, vectors)["total"].values()) == 0


@pytest.mark.parametrize("op", ["add", "mul", "div", "sqrt"])
def test_opcost_kernels_stay_scalar_after_shadelab_turned_slp_on(op):
    """The op-cost microbenchmark times scalar operations: its kernels must not be vectorised even though
    importing the renderer (shadelab._jit) turns LLVM's SLP vectoriser on for the process."""
    import re

    import numba

    import shadelab._jit  # noqa: F401  (sets numba.config.SLP_VECTORIZE = 1)
    from shadelab.ops.opcost import opcost_kernel

    assert numba.config.SLP_VECTORIZE == 1
    for kind in ("lat", "tp"):
        for dtype, suffix in (("float32", "ps"), ("float64", "pd")):
            f = opcost_kernel(kind, op, dtype)
            asm = f.inspect_asm(f.signatures[0])
            name = {"add": "add", "mul": "mul", "div": "div", "sqrt": "sqrt"}[op]
            assert not re.search(rf"\bv?{name}{suffix}\b", asm), (kind, dtype, op)
    assert numba.config.SLP_VECTORIZE == 1  # restored


def test_claim_notes_and_verdicts_follow_the_counts(monkeypatch):
    # every number and reading in a claim comes from the counts: give binary one more mul per pixel and
    # the verdicts turn, the notes stop confirming the paper, and the figures follow
    import copy

    from shadelab.ops import claims

    real = claims.count_many

    def skewed(jobs, *a, **kw):
        out = []
        for (spec, X, _v), r in zip(jobs, real(jobs, *a, **kw)):
            if spec.startswith("binary"):
                r = copy.deepcopy(r)
                r["normalize"]["mul"] += int(X)
            out.append(r)
        return out

    monkeypatch.setattr(claims, "count_many", skewed)
    ev = claims.Evidence(measure=False)
    (point,) = claims.claim_binary_interior_point(ev)
    assert point["verdict"] == "does not hold" and "1 mul per interior point" in point["measured"], point
    (removed,) = claims.claim_mul_removed(ev)
    assert removed["verdict"] == "does not hold" and "confirm" not in removed["note"], removed
    assert "neither reading" in removed["note"] and "-2, 2, 10, 26, 58, 122 against" in removed["measured"]
    (long,) = claims.claim_long_spans(ev)
    assert "saves 2 of 12 mul and nothing else" in long["note"], long
    monkeypatch.setattr(claims, "count_many", real)
    (removed,) = claims.claim_mul_removed(claims.Evidence(measure=False))
    assert removed["verdict"] == "holds" and "confirm the reading 3(2^k − 2)" in removed["note"]


def test_a_claim_is_one_function_of_the_list():
    from shadelab.ops import claims

    rows = [row for claim in claims.CLAIMS[:4] for row in claim(claims.Evidence(measure=False))]
    assert [r["verdict"] for r in rows] == ["holds"] * 4
    assert len({c.__name__ for c in claims.CLAIMS}) == len(claims.CLAIMS)
