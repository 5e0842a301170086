"""Frame time of the default scene under each OpenMP wait policy (docs/design.md, Threads on a busy
machine): each policy in a fresh process (the policy is read when the threads start), alternated over
rounds; median of 60 warm frames of one `Renderer` per run.

    python benchmarks/omp_wait.py [--rounds 3] [--method phong]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys

CHILD = """
import statistics, sys, time, shadelab
r = shadelab.Renderer(shadelab.default_scene())
for _ in range(5):
    r.render(sys.argv[1])
ts = []
for _ in range(60):
    t = time.perf_counter(); r.render(sys.argv[1]); ts.append((time.perf_counter() - t) * 1e3)
print(f"{statistics.median(ts):.2f}")
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--method", default="phong")
    a = ap.parse_args()
    policies = ("unset", "passive", "active")
    res: dict = {p: [] for p in policies}
    for _ in range(a.rounds):
        for p in policies:
            env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
            if p != "unset":
                env["OMP_WAIT_POLICY"] = p.upper()
            out = subprocess.run([sys.executable, "-c", CHILD, a.method], env=env, capture_output=True,
                                 text=True, check=True)
            res[p].append(float(out.stdout.strip()))
    for p, v in res.items():
        print(f"OMP_WAIT_POLICY {p:8s} ms per frame (median of 60), per round: {', '.join(f'{x:.2f}' for x in v)}")


if __name__ == "__main__":
    main()
