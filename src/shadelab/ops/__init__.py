"""Operation counts of span methods, from the renderer's own source, and the paper's claims checked on them.

* `count_ops(spec, span_pixels, vectors="N")` -> {stage: {op: count}} for stages interpolate, normalize,
  shade and total; ops `OPS` (add, mul, div, sqrt, trig, pow, cmp, neg; abs/escape/... when they occur).
* `count_many([(spec, X, vectors), ...])` the same for many jobs in one counting subprocess.
* `paper_claims(measure=True)` -> list of {claim, paper, measured, verdict, note} (see `shadelab.ops.claims`).

Modules: `counter` (the parent side: jobs, subprocesses, cache), `counting` (the child: the counting number
type and the pipeline it runs), `forms` (closed forms), `claims` (the paper's claims), `opcost` (this CPU's
cost of add, mul, div, sqrt); the claims time the span methods with `bench.runner`, the benchmark's harness.
"""
from .counter import MAX_SPAN, OPS, STAGES, VECTORS, count_many, count_ops, run_child


def paper_claims(measure: bool = True) -> list[dict]:
    from .claims import paper_claims as _pc

    return _pc(measure=measure)


__all__ = ["MAX_SPAN", "OPS", "STAGES", "VECTORS", "count_many", "count_ops", "paper_claims", "run_child"]
