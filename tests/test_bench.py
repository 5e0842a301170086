"""shadelab bench: --quick runs, JSON schema, ratios recomputed from the stored rounds, plot written.

No test asserts a speed."""
from __future__ import annotations

import json
import random
import statistics
import subprocess
import sys

import pytest

from shadelab.bench import SCHEMA, run_benchmarks
from shadelab.bench.runner import Case, Group, measure_group, paired_ratios

from conftest import gl_status, need

MACHINE_KEYS = {"cpu_model", "cores", "numba_version", "numpy_version", "threading_layer", "date"}
CASE_KEYS = {"median", "min", "max", "ratio", "ratios", "samples", "unit", "label", "group", "first_call_s"}
METHODS = ["phong-scalar", "phong", "binary:k=2,tail=exact", "binary:k=2,layout=soa", "binary:k=3,layout=soa"]


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "shadelab", *map(str, args)], capture_output=True, text=True,
                          timeout=900)


@pytest.fixture(scope="module")
def cli_report(tmp_path_factory):
    d = tmp_path_factory.mktemp("bench")
    js, png = d / "bench.json", d / "bench.png"
    res = run_cli("bench", "--suite", "all", "--quick", "--rounds", "3", "--methods", ",".join(METHODS),
                  "--json", js, "--plot", png)
    assert res.returncode == 0, res.stderr
    return json.loads(js.read_text()), png, res.stdout


def test_json_schema(cli_report):
    rep, _png, _out = cli_report
    assert rep["schema"] == SCHEMA
    assert MACHINE_KEYS <= set(rep["machine"])
    assert rep["machine"]["threading_layer"].startswith("shadelab thread pool")
    assert set(rep["suites"]) == {"normalization", "frame", "threads", "peer"}
    n = 0
    for name, suite in rep["suites"].items():
        for case in suite["cases"]:
            assert CASE_KEYS <= set(case), (name, set(case) ^ CASE_KEYS)
            assert case["min"] <= case["median"] <= case["max"]
            assert len(case["samples"]) == rep["config"]["rounds"]
            n += 1
    assert n > 0
    assert "peak_rss_bytes" in rep["suites"]["frame"]


def test_normalization_cases(cli_report):
    rep, _png, _out = cli_report
    cases = rep["suites"]["normalization"]["cases"]
    assert {c["label"].partition(":")[0] for c in cases} == {"phong-scalar", "phong", "binary"}
    assert {(c["nvec"], c["shade"]) for c in cases} == {(1, False), (1, True), (3, False), (3, True)}
    assert all(c["unit"] == "ns/px" and c["valid"] for c in cases)
    base = [c for c in cases if c["label"] == "phong-scalar"]
    assert all(c["ratio"] == pytest.approx(1.0) for c in base)


def test_the_best_binary_of_each_layout_is_reported(cli_report):
    from shadelab.bench.report import best_binary

    rep, _png, out = cli_report
    cases = rep["suites"]["normalization"]["cases"]
    best = best_binary(cases)
    groups = {c["group"] for c in cases}
    assert len(best) == 4 * len(groups)  # phong-scalar, phong, the best scalar binary, the best soa binary
    for g in groups:
        rows = [r for r in best if r["group"] == g]
        assert [r["label"] for r in rows[:2]] == ["phong-scalar", "phong"]
        soa = [c for c in cases if c["group"] == g and c["label"].endswith("layout=soa")]
        assert rows[3] is min(soa, key=lambda c: c["median"])
        assert rows[2]["label"].endswith("layout=scalar")
    assert "the paper's method at its best" in out


def test_ratios_recomputed_from_rounds(cli_report):
    rep, _png, _out = cli_report
    for suite in rep["suites"].values():
        by = {(c["group"], c["label"]): c for c in suite["cases"]}
        for c in suite["cases"]:
            for base, r in c["ratios"].items():
                b = by[(c["group"], base)]
                per_round = [x / y for x, y in zip(b["samples"], c["samples"])]
                assert r["samples"] == pytest.approx(per_round)
                assert r["median"] == pytest.approx(statistics.median(per_round))
            if c["ratio_to"]:
                assert c["ratio"] == c["ratios"][c["ratio_to"]]["median"]


def test_frame_fields_and_plot(cli_report):
    rep, png, out = cli_report
    for c in rep["suites"]["frame"]["cases"]:
        assert c["fps"] == pytest.approx(1e3 / c["median"])
        assert {"setup_ms", "raster_shade_ms"} <= set(c["extras"])
        # the method's own time inside the frame, measured in the band kernel
        assert c["extras"]["method_ns_per_px"]["median"] > 0
        assert c["extras"]["thread_fill_ms"]["median"] > 0
    stages = rep["suites"]["frame"]["stages"]
    assert {c["label"] for c in stages} == {"flat", "gouraud", "phong", "phong-scalar"}
    for c in stages:  # measured where they run: colour methods have no normalisation or lighting
        ex = c["extras"]
        assert ex["thread_visibility_ms"]["median"] > 0 and ex["thread_write_ms"]["median"] > 0
        colour = c["label"] in ("flat", "gouraud")
        assert (ex["thread_light_ms"]["median"] == 0) == colour, c["label"]
    assert {c["threads"] for c in rep["suites"]["threads"]["cases"]} >= {1}
    peer = rep["suites"]["peer"]
    ok, why = gl_status()
    if ok:  # the OpenGL peer ran: each shadelab frame against the GL frames with the same outputs
        assert {c["label"] for c in peer["cases"]} == {
            "image: opengl rgba8", "image: opengl rgba32f", "image: shadelab",
            "image+normals: opengl", "image+normals: shadelab"}
        for c in peer["cases"]:
            if c["backend"] == "shadelab":  # compared with every GL frame of its group, and only those
                gl = {d["label"] for d in peer["cases"] if d["group"] == c["group"] and d["backend"] == "opengl"}
                assert gl and set(c["ratios"]) == gl
                assert ("normal" in c["outputs"]) == c["label"].startswith("image+normals")
        assert all(a["level_max"] <= 1 for a in peer["agreement"])
    else:
        need("gl", False, why)
    assert png.is_file() and png.stat().st_size > 1000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "normalization" in out


def test_every_table_fits_80_columns_with_names_whole(cli_report):
    """stdout is a pipe here, so rich lays the tables out for 80 columns: no name may be cut."""
    _rep, _png, out = cli_report
    assert max(len(line) for line in out.splitlines()) <= 80 and "…" not in out
    names = {"normalization:", "frame:", "threads:", "phong-scalar", "binary:k=2,", "tail=exact"}
    if gl_status()[0]:
        names |= {"peer:", "rgba8", "rgba32f", "shadelab"}
    assert names <= set(out.split()), out


def test_runner_interleaves_and_pairs():
    """Rounds are shuffled per round and ratios are paired by round."""
    calls = []
    t = {"a": 2.0, "b": 1.0}

    def make(name):
        def fn(reps):
            calls.append(name)
            return t[name] * reps
        return fn

    g = Group("x", "g", [Case("a", "a", make("a"), "s"), Case("b", "b", make("b"), "s")], ("a",))
    res = measure_group(g, 6, random.Random(1))
    assert len(calls) == 2 + 6 * 2  # warm-up, then one call per case per round
    rounds = [tuple(calls[2 + 2 * i: 4 + 2 * i]) for i in range(6)]
    assert set(rounds) == {("a", "b"), ("b", "a")}
    b = res[1]
    assert b["ratio"] == pytest.approx(2.0) and b["samples"] == [1.0] * 6
    assert paired_ratios([2.0, 4.0], [1.0, 1.0]) == [2.0, 4.0]


def test_bad_cli_input():
    r = run_cli("bench", "--suite", "nope", "--quick")
    assert r.returncode == 2 and "--suite" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    with pytest.raises(ValueError):
        run_benchmarks(["normalization"], quick=True, rounds=0)


def test_cli_methods_grammar():
    """`bench --methods` reads the one method-list grammar (spans.registry.split_methods)."""
    r = run_cli("bench", "--quick", "--suite", "normalization", "--methods", "binary:k=2;tail=exact")
    assert r.returncode == 2 and "no method before it" in r.stderr


def _report(load, end_load, ratio_samples):
    """A bench report with one normalization case: binary:k=2 against phong-scalar, paired per round."""
    ratio = {"median": statistics.median(ratio_samples), "min": min(ratio_samples), "max": max(ratio_samples),
             "samples": ratio_samples}
    case = {"group": "short spans 2 vectors", "label": "binary:k=2",
            "ratios": {"phong-scalar": ratio, "phong": {"median": 1.0, "min": 0.98, "max": 1.02}}}
    base = {"group": "short spans 2 vectors", "label": "phong-scalar",
            "ratios": {"phong-scalar": {"median": 1.0, "min": 1.0, "max": 1.0}}}
    return {"machine": {"cores": 2, "affinity_cores": 2, "loadavg": [load, 1, 1], "loadavg_end": [end_load, 1, 1]},
            "suites": {"normalization": {"cases": [base, case]}}}


def test_bench_warns_when_the_machine_is_busy_or_the_rounds_disagree():
    """`bench --quick` gave no warning under load while its ratios contradicted each other (binary:k=2
    2.66x faster than phong-scalar in one round, 0.77x in another)."""
    from shadelab.bench.report import trust_warnings

    assert trust_warnings(_report(0.3, 0.9, [1.9, 2.0, 2.1])) == []
    busy = trust_warnings(_report(4.4, 3.9, [1.9, 2.0, 2.1]))
    assert len(busy) == 1 and "busy (load average 4.4 then 3.9 on 2 cores)" in busy[0], busy
    split = trust_warnings(_report(0.3, 0.5, [0.77, 1.5, 2.66]))
    assert len(split) == 1 and "rounds disagree: in 1 of 2 comparisons" in split[0], split
    assert "binary:k=2 against phong-scalar: 0.77x to 2.66x" in split[0], split


def test_bench_cli_prints_the_warnings_after_its_tables(monkeypatch):
    """Through the command (its run replaced by a fixed report): each warning one line on stderr."""
    from typer.testing import CliRunner

    import shadelab.bench as bench
    from shadelab.cli import app, register_commands

    register_commands()
    rep = _report(4.4, 3.9, [0.77, 1.5, 2.66])
    rep["machine"].update(cpu_model="AMD EPYC", numba_version="0", numpy_version="0", date="today")
    rep["config"] = {"rounds": 3, "quick": True}
    rep["suites"] = {}
    monkeypatch.setattr(bench, "run_benchmarks", lambda *a, **k: rep)
    r = CliRunner().invoke(app, ["bench", "--quick"])
    assert r.exit_code == 0, r.output
    assert "shadelab: warning: the machine was busy (load average 4.4 then 3.9 on 2 cores)" in r.output, r.output
