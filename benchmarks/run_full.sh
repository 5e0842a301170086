#!/usr/bin/env bash
# The full benchmark run behind benchmarks/README.md. Run it on a quiet machine (nothing else compiling
# or testing): it takes several minutes and writes benchmarks/results/full.{json,png} and full.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p benchmarks/results
# numba compiles (or loads from its cache) before any timing; the first-call times are in the JSON.
shadelab bench --suite all --rounds 5 --seed 0 \
    --json benchmarks/results/full.json --plot benchmarks/results/full.png \
    | tee benchmarks/results/full.txt
