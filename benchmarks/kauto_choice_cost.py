"""What binary:k=auto's choice of k costs per span, two ways:

1. the choice alone, the closed form (`spans.bound.choose_all`: the kernels' `choose_k` in a loop over spans,
   with the copy of each span's inputs the batch loops make anyway) and the walk it replaced
   (`choose_all_walk`) timed in one run, interleaved, and the same loop with the copies and no choice
   (`copy_all`): ns per span of each loop, and of each loop less the copies (what the choice adds to a batch
   loop, which copies anyway);
2. the method's own time (normalization suite harness, `shadelab.bench.suites.time_span_methods`) of k=auto
   against the fixed k it chooses, on spans for which it chooses that one k everywhere (seeded spans of
   one length and one angle), the difference in ns per span.

    python benchmarks/kauto_choice_cost.py [--spans 20000] [--vectors 1,3] [-o benchmarks/results/kauto_choice_cost.txt]
"""
from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import llvmlite.binding as llvm
import numpy as np

from shadelab.bench.suites import time_span_methods
from shadelab.spans.bound import budget_limit, choose_all, choose_all_walk, chosen_k, copy_all


def spans(count, n, angle_deg, nvec, seed=0):
    """count spans of n pixels whose every vector turns by angle_deg, unit ends (the workload's form)."""
    rng = np.random.default_rng(seed)
    a0 = np.empty((count, 3 * nvec), np.float32)
    da = np.empty((count, 3 * nvec), np.float32)
    for j in range(nvec):
        a = rng.normal(size=(count, 3))
        a /= np.linalg.norm(a, axis=1, keepdims=True)
        r = rng.normal(size=(count, 3))
        ax = r - np.sum(r * a, axis=1, keepdims=True) * a
        ax /= np.linalg.norm(ax, axis=1, keepdims=True)
        t = np.radians(angle_deg)
        b = a * np.cos(t) + np.cross(ax, a) * np.sin(t)
        a0[:, 3 * j:3 * j + 3] = a
        da[:, 3 * j:3 * j + 3] = (b - a) / (n - 1)
    return np.full(count, n, np.int64), a0, da


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--spans", type=int, default=20000)
    ap.add_argument("--vectors", default="1,3")
    ap.add_argument("-o", "--out", default=str(Path(__file__).parent / "results" / "kauto_choice_cost.txt"))
    a = ap.parse_args()
    lines = [f"binary:k=auto's choice of k per span (python benchmarks/kauto_choice_cost.py); "
             f"CPU {llvm.get_host_cpu_name()}, {os.cpu_count()} cores shared with other jobs; load average at the "
             f"start {os.getloadavg()[0]:.1f}", ""]
    spec = "binary:k=auto,tail=exact"
    for nvec in (int(v) for v in a.vectors.split(",")):
        for n, angle in ((9, 10.0), (33, 10.0), (129, 10.0)):
            ns, a0, da = spans(a.spans, n, angle, nvec)
            ks = chosen_k(spec, ns, a0, da, nvec)
            k = int(ks[0])
            assert (ks == k).all()
            out = np.zeros(len(ns), np.int64)
            args = (len(ns), ns, a0, da, nvec, True, budget_limit(0.1), np.zeros(3 * nvec, np.float32),
                    np.zeros(3 * nvec, np.float32), out)
            loops = {"closed form": choose_all, "walk": choose_all_walk, "copies only": copy_all}
            per = {name: [] for name in loops}
            for fn in loops.values():
                fn(*args)
            for _ in range(31):  # interleaved rounds; the median of each
                for name, fn in loops.items():
                    t = time.perf_counter()
                    fn(*args)
                    per[name].append((time.perf_counter() - t) / len(ns) * 1e9)
            med = {name: statistics.median(v) for name, v in per.items()}
            alone = med["closed form"]
            fixed = f"binary:k={k},tail=exact" if k > 0 else "phong-scalar"
            tm = time_span_methods([spec, fixed], ns, nvec=nvec, shade=False, rounds=9, inputs=(a0, da))
            diff = (tm[spec]["ns_per_px"] - tm[fixed]["ns_per_px"]) * n
            lines.append(f"vectors {nvec}, spans of {n} px turning {angle:g}°: k chosen {k} on every span; "
                         f"choice loop: closed form {med['closed form']:.2f}, walk {med['walk']:.2f}, copies only "
                         f"{med['copies only']:.2f} ns/span, so the choice adds {alone - med['copies only']:.2f} "
                         f"(closed form) against {med['walk'] - med['copies only']:.2f} (walk); method time k=auto "
                         f"{tm[spec]['ns_per_px']:.3f} vs {fixed} {tm[fixed]['ns_per_px']:.3f} ns/px: {diff:+.2f} ns/span")
            print(lines[-1], flush=True)
    lines.append(f"load average at the end {os.getloadavg()[0]:.1f}")
    Path(a.out).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
