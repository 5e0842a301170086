"""Run the README's own commands and store the figures its text quotes: benchmarks/results/readme_figures.json.

    python tools/readme_figures.py            # run them (minutes on 2 cores, more with a cold kernel cache)

Each figure is kept with the command that produced it, exactly as the README writes it (the outputs are
sent to a scratch folder: `-o` and `--metrics-json` change where files go, not what is measured), and the
text the README quotes it in; tests/test_docs.py checks that the README says each of those texts beside
its command (whitespace as one space). The first render's time is not here: it is benchmarks/results/cold_start.json's, measured
by a fresh-clone run (tests/test_docs.py ties that one too, once the file exists).
"""
from __future__ import annotations

import datetime as dt
import json
import os
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "readme_figures.json"

ANIMATE = "shadelab animate -m 'gouraud,phong,phong-scalar,binary:k=2,binary:k=2,tail=exact'"
COMPARE = "shadelab compare examples/spot.json"


def _run(command: str, extra: list[str]) -> None:
    argv = [sys.executable, "-m", "shadelab", *shlex.split(command)[1:], *extra]
    r = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"readme_figures: {command} failed ({r.returncode}): {r.stderr.strip()[-2000:]}")


def main() -> int:
    load_start = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        metrics = Path(tmp) / "animate.json"
        _run(ANIMATE, ["-o", str(Path(tmp) / "a.mp4"), "--metrics-json", str(metrics)])
        anim = json.loads(metrics.read_text())["methods"]
        _run(COMPARE, ["-o", str(Path(tmp) / "spot-compare"), "--no-ops"])
        spot = json.loads((Path(tmp) / "spot-compare" / "metrics.json").read_text())["methods"]
    g, b2 = anim["gouraud"], anim["binary:k=2"]
    exact = next(v for k, v in anim.items() if k.startswith("binary:k=2,tail=exact"))
    s2 = next(v for k, v in spot.items() if k.startswith("binary:k=2"))
    figures = [
        {"command": ANIMATE, "what": "Gouraud's pops on the default teapot", "value": g["pops"],
         "text": f"gives {g['pops']} pops"},
        {"command": ANIMATE, "what": "Gouraud's mean temporal error (levels)", "value": g["temporal_mean"],
         "text": f"a mean of {g['temporal_mean']:.2f} levels"},
        {"command": ANIMATE, "what": "binary:k=2's pops", "value": b2["pops"], "text": f"`binary:k=2` {b2['pops']} pops"},
        {"command": ANIMATE, "what": "pops of tail=exact and phong-scalar", "value": [exact["pops"], anim["phong-scalar"]["pops"]],
         "text": "`tail=exact` and `phong-scalar` none" if exact["pops"] == anim["phong-scalar"]["pops"] == 0 else None},
        {"command": COMPARE, "what": "spot, binary:k=2: largest normal angle error (degrees)",
         "value": s2["angle_max_deg"], "text": f"{s2['angle_max_deg']:.2f}° and"},
        {"command": COMPARE, "what": "spot, binary:k=2: largest 8-bit error (levels)", "value": s2["level_max"],
         "text": f"and {s2['level_max']:g} levels on spot"},
    ]
    from shadelab.bench.machine import machine_info

    OUT.write_text(json.dumps({
        "written_by": "python tools/readme_figures.py", "date": dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "machine": {k: v for k, v in machine_info().items() if k in ("cpu_model", "llvm_cpu", "cores")},
        "loadavg": [load_start, os.getloadavg()[0]], "figures": figures,
        "animate_teapot": {m: {k: v[k] for k in ("temporal_mean", "temporal_p99", "temporal_max", "pops")
                               if k in v} for m, v in anim.items()}}, indent=1) + "\n")
    print(f"readme_figures -> {OUT.relative_to(ROOT)}")
    for f in figures:
        print(f"  {f['what']}: {f['value']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
