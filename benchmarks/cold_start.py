"""Cold start: how long a new user waits, each case in fresh processes with fresh kernel-cache folders.

    python benchmarks/cold_start.py                    # every row, once each; prints one table
    python benchmarks/cold_start.py --repeat 3 --json benchmarks/results/cold_start.json
    python benchmarks/cold_start.py --rows render,help

Rows (issue "A first image in seconds"):
  render   `shadelab render` on the built-in default scene, empty kernel cache: wall and CPU seconds
  method   each further method in the same process, empty cache, after the first image (phong): its
           first frame's wall and CPU seconds (what compare, the viewer's menu and a sweep worker pay)
  compile  `shadelab compile` (every registered method), empty cache, one job
  help     `shadelab --help` (best of 5)
  widget   the notebook widget's first frame in a fresh kernel, warm cache (benchmarks/widget_fps.py's
           "fresh" case: `import shadelab` only before the widget's cell)
  warm     `shadelab render` again on the cache the render row left (the second run a user makes)
CPU seconds are the process's user + system time: numba compiles on one thread, so on a shared machine
they are what the wall time would be on a quiet one. The load average is printed with the table.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROWS = ("render", "method", "compile", "help", "widget", "warm")
METHOD_SCRIPT = r"""
import json, sys, time
import shadelab
t0, c0 = time.perf_counter(), time.process_time()
shadelab.render(None, "phong")
out = {"phong (first image, in-process)": [time.perf_counter() - t0, time.process_time() - c0]}
torus = shadelab.default_scene().with_changes(mesh={"primitive": "torus"})  # truth draws analytic surfaces
for m in json.loads(sys.argv[1]):
    t0, c0 = time.perf_counter(), time.process_time()
    shadelab.render(torus if m == "truth" else None, m)
    out[m] = [time.perf_counter() - t0, time.process_time() - c0]
print(json.dumps(out))
"""
FURTHER = ["gouraud", "flat", "phong-scalar", "slerp", "binary:k=2", "binary:k=2,tail=exact", "binary:k=3",
           "binary:k=2,layout=soa", "binary:k=auto", "equal-angle", "truth"]


def _env(cache: str) -> dict:
    return dict(os.environ, SHADELAB_CACHE_DIR=cache, NUMBA_CACHE_DIR=cache)


def _timed(cmd, env, cwd) -> tuple[float, float, str]:
    """(wall s, CPU s of the child, stdout) of one command."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise SystemExit(f"cold_start: {' '.join(cmd)} failed ({r.returncode}): {r.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, r.stdout


def shadelab_cmd(*args) -> list[str]:
    return [sys.executable, "-m", "shadelab", *args]


def run(rows, repeat: int) -> dict:
    res: dict = {"load_before": os.getloadavg(), "machine": _machine(), "rows": {}}
    work = Path(tempfile.mkdtemp(prefix="cold-start-"))
    try:
        for i in range(repeat):
            cache = str(work / f"cache-{i}")
            if "render" in rows:
                w, c, _ = _timed(shadelab_cmd("render", "-o", str(work / "a.png")), _env(cache), work)
                res["rows"].setdefault("render", []).append({"wall": w, "cpu": c})
            if "warm" in rows:
                w, c, _ = _timed(shadelab_cmd("render", "-o", str(work / "b.png")), _env(cache), work)
                res["rows"].setdefault("warm", []).append({"wall": w, "cpu": c})
            if "method" in rows:
                _, _, out = _timed([sys.executable, "-c", METHOD_SCRIPT, json.dumps(FURTHER)],
                                   _env(str(work / f"m-{i}")), work)
                res["rows"].setdefault("method", []).append(json.loads(out))
            if "compile" in rows:
                w, c, _ = _timed(shadelab_cmd("compile", "--jobs", "1"), _env(str(work / f"c-{i}")), work)
                res["rows"].setdefault("compile", []).append({"wall": w, "cpu": c})
            if "help" in rows:
                best = min(_timed(shadelab_cmd("--help"), _env(cache), work)[0] for _ in range(5))
                res["rows"].setdefault("help", []).append({"wall": best})
            if "widget" in rows:
                sys.path.insert(0, str(HERE))
                import widget_fps

                os.environ["SHADELAB_CACHE_DIR"] = cache
                _timed(shadelab_cmd("render", "-o", str(work / "c.png")), _env(cache), work)  # the cache warm
                r = widget_fps.first_frame(512, None, "fresh")
                res["rows"].setdefault("widget", []).append(r)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    res["load_after"] = os.getloadavg()
    return res


def _machine() -> str:
    try:
        sys.path.insert(0, str(HERE.parent / "src"))
        from shadelab.bench.machine import machine_info

        m = machine_info()
        return ", ".join(f"{k} {v}" for k, v in m.items() if k in ("cpu_model", "llvm_cpu", "cores", "numba_version"))
    except Exception as e:  # noqa: BLE001  (a description only)
        return f"unknown ({e})"


def table(res: dict) -> str:
    lines = [f"cold start on {res['machine']}; load {res['load_before'][0]:.1f} before, "
             f"{res['load_after'][0]:.1f} after", "", "| measure | wall s (runs) | CPU s (runs) |", "|---|---|---|"]

    def fmt(xs):
        return ", ".join(f"{x:.2f}" for x in xs)

    rows = res["rows"]
    for key, label in (("render", "cold `shadelab render`, empty cache"), ("warm", "`shadelab render` again, warm cache"),
                       ("compile", "`shadelab compile` (every method), empty cache"), ("help", "`shadelab --help`")):
        if key in rows:
            lines.append(f"| {label} | {fmt([r['wall'] for r in rows[key]])} | "
                         f"{fmt([r['cpu'] for r in rows[key]]) if 'cpu' in rows[key][0] else '-'} |")
    if "method" in rows:
        for m in rows["method"][0]:
            lines.append(f"| first frame of {m}, same process, cold cache | {fmt([r[m][0] for r in rows['method']])} "
                         f"| {fmt([r[m][1] for r in rows['method']])} |")
    if "widget" in rows:
        lines.append(f"| widget's first frame, fresh kernel, warm cache | "
                     f"{fmt([r['seconds'] for r in rows['widget']])} | - |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", default=",".join(ROWS), help=f"comma-separated, of {', '.join(ROWS)}")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--json", help="write the results here as well")
    a = ap.parse_args(argv)
    rows = [r.strip() for r in a.rows.split(",") if r.strip()]
    bad = [r for r in rows if r not in ROWS]
    if bad or a.repeat < 1:
        print(f"cold_start: unknown rows {bad} (known: {', '.join(ROWS)})" if bad else "cold_start: --repeat >= 1",
              file=sys.stderr)
        return 2
    res = run(rows, a.repeat)
    text = table(res)
    print(text)
    if a.json:
        res["table"] = text
        if "render" in res["rows"]:  # the README's first-render sentence quotes this (tests/test_docs.py)
            walls = sorted(r["wall"] for r in res["rows"]["render"])
            res["readme_text"] = f"about {walls[len(walls) // 2]:.0f} s on 2 cores"
        Path(a.json).write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
