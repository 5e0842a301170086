"""Operations per pixel for the viewer's stats line: `shadelab.ops.count_ops`, off the render path.

Counting runs the kernels uncompiled in a subprocess (about a second), so it happens in one background
thread, once per (method, span length), and a frame whose count is not ready yet says so; the socket
sends the count when it arrives. The span length is the frame's typical span, estimated from its pixels per
visible triangle (a triangle of A pixels has spans of about sqrt(A / 2)) and rounded to a power of two, so
an orbit asks for a handful of counts, not one per frame.
"""
from __future__ import annotations

import math
import threading
from concurrent.futures import Future, ThreadPoolExecutor

from ..frame import FrameStats
from ..ops import count_ops
from ..spans.registry import MethodSpec

MAX_COUNTED_SPAN = 4096


def span_estimate(stats: FrameStats) -> int:
    """The power of two nearest the frame's typical span: sqrt(pixels per drawn triangle / 2)."""
    if not stats.triangles_drawn:
        return 1
    x = math.sqrt(stats.pixels_shaded / stats.triangles_drawn / 2.0)
    return int(min(MAX_COUNTED_SPAN, 2 ** max(0, round(math.log2(max(x, 1.0))))))


def scene_vectors(scene) -> str:
    """The vectors a scene interpolates, as `count_ops` names them: N alone for directional lights and an
    infinite viewer, else NLV (normal, one point light, local viewer; the nearest it counts)."""
    point = any(light.type == "point" for light in scene.lights)
    return "NLV" if point or scene.viewer == "local" else "N"


def per_pixel(spec, span: int, vectors: str) -> dict:
    """Every stage's operations of one `span`-pixel span, per pixel: {"per_px", "by_op", "span_px", ...}."""
    total = count_ops(spec, span, vectors)["total"]
    return {"per_px": sum(total.values()) / span, "by_op": {op: v / span for op, v in total.items() if v},
            "span_px": span, "vectors": vectors}


class OpsCounter:
    """Counts per (method, span), made in one background thread and kept for the server's life."""

    def __init__(self, vectors: str):
        self.vectors = vectors
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="shadelab-ops")
        self._futures: dict[tuple[str, int], Future] = {}
        self._lock = threading.Lock()

    def lookup(self, spec: MethodSpec, stats: FrameStats) -> tuple[int, dict | None, Future]:
        """The span length counted for this frame, its count if ready (else None), and the future that
        will hold it."""
        key = (str(spec), span_estimate(stats))
        with self._lock:
            fut = self._futures.get(key)
            if fut is None or fut.cancelled():  # cancelled: the pool was shut down before it ran
                fut = self._futures[key] = self._pool.submit(self._count, *key)
        return key[1], (fut.result() if fut.done() else None), fut

    def _count(self, spec: str, span: int) -> dict:
        try:
            return {"method": spec, **per_pixel(spec, span, self.vectors)}
        except Exception as exc:  # a count that fails is shown as such; the viewer goes on
            return {"method": spec, "span_px": span, "vectors": self.vectors, "error": str(exc).splitlines()[0]}

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)
