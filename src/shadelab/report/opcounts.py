"""Operation counts per pixel for a comparison's methods (from `shadelab.ops`, the counted kernels)."""
from __future__ import annotations

#: Counts per pixel are measured on one span of this many pixels, for these vector sets.
OPS_SPAN_PIXELS = 10
OPS_VECTORS = ("N", "NLV")


def ops_per_pixel(specs: list[str], span_pixels: int = OPS_SPAN_PIXELS,
                  vectors: tuple[str, ...] = OPS_VECTORS) -> tuple[dict, str]:
    """{spec: {vectors: {"total": float, "stages": {stage: {op: float}}}}} per pixel of one span, and the
    sentence that says what they are (for the page and metrics.json)."""
    from ..ops import count_many

    jobs = [(s, v) for s in specs for v in vectors]
    results = count_many([(s, span_pixels, v) for s, v in jobs])
    out: dict = {}
    for (s, v), res in zip(jobs, results):
        stages = {st: {op: c / span_pixels for op, c in ops.items()} for st, ops in res.items() if st != "total"}
        total = sum(c for ops in stages.values() for c in ops.values())
        out.setdefault(s, {})[v] = {"total": total, "stages": stages}
    return out, (f"operation counts per pixel of one {span_pixels}-pixel span (counted by shadelab.ops; "
                 f"N = normal only, NLV = normal, light and view vectors)")
