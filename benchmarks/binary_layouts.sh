#!/usr/bin/env bash
# The paper's method at its best (issue 14): binary:k=2 with every tail and divisor rule in both layouts
# (scalar: span by span; soa: vectorised across segments), k=3 in both, against phong-scalar and phong,
# on short and long spans, N and N+L+V, with and without lighting, in one run. The README's verdicts come
# from its "at its best" table. Run it on a quiet machine.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p benchmarks/results
rules="binary:k=2;binary:k=2,tail=exact;binary:k=2,divisor=shared;binary:k=2,tail=exact,divisor=shared"
soa="${rules//;/,layout=soa;},layout=soa"
shadelab bench --suite normalization --rounds 5 --seed 0 \
    --methods "phong-scalar;phong;${rules};${soa};binary:k=3;binary:k=3,layout=soa" \
    --json benchmarks/results/binary_layouts.json | tee benchmarks/results/binary_layouts.txt
