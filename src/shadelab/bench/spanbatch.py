"""The normalization suite's workload: a batch of spans run through a method exactly as the renderer runs it.

`run_span_batch` is one numba kernel. It walks the batch in blocks of about `BLOCK` pixels (so the block
stays in L1/L2); for each block it calls `spans.dispatch.fill_spans` (the spans of the block, as the
renderer hands a row's runs), writing into a contiguous SoA block
`out` of shape (3*nvec, 1, block); then, for KIND_RAW methods, `shading.lighting.normalize_range` over the
block, and when `shade` is true `shade_range` over it (it writes `acc`). These are the functions
`raster.kernel.render_bands` calls, with the same arguments, so the timed cost is the method's whole cost
(interpolate + normalize), with `shade` the lighting too. The kernel returns a checksum (one value per
block) and writes caller-visible arrays, so none of the work is dead code.

`SpanBatch` holds the inputs (lengths, block offsets, a0, da from `shadelab.workload`) and the scratch.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._jit import kernel
from ..raster.kernel import MAX_K, OVERSHOOT
from ..shading.lighting import normalize_range, shade_range
from ..spans.dispatch import fill_spans
from ..spans.registry import KIND_RAW

BLOCK = 2048  # pixels per block: 9 planes x 2048 x 4 B = 72 KiB of G-buffer, in L2


@kernel
def run_span_batch(method_id, ip, kind, nvec, lengths, offsets, a0, da, out, tmp, shade,
                   lsrc, lconst, lcol, vsrc, vconst, uni, ipow, acc, work):
    """Run spans offsets[b]..offsets[b+1]-1 of each block b through the method, then normalise
    (KIND_RAW) and shade (if `shade`) the block. Returns a float64 checksum of the outputs."""
    check = 0.0
    nb = offsets.shape[0] - 1
    most = 1
    for b in range(nb):
        most = max(most, offsets[b + 1] - offsets[b])
    # first pixels and rows of one block's spans: block-sized scratch, as the renderer's per-row arrays
    # (full-length arrays would add ~16 bytes of memory traffic per span that the renderer never has)
    xs = np.empty(most, np.int64)
    rows = np.zeros(most, np.int64)
    a0v = np.empty(a0.shape[1], a0.dtype)
    dav = np.empty(a0.shape[1], a0.dtype)
    for b in range(nb):
        s0, s1 = offsets[b], offsets[b + 1]
        x = 0
        for s in range(s0, s1):
            xs[s - s0] = x
            x += lengths[s]
        fill_spans(method_id, ip, s1 - s0, lengths[s0:s1], xs, rows, a0[s0:s1], da[s0:s1],
                   nvec, out, tmp, a0v, dav)
        if x == 0:
            continue
        if kind == KIND_RAW:
            normalize_range(out, nvec, 0, 0, x)
        if shade:
            shade_range(out, nvec, 0, 0, x, lsrc, lconst, lcol, vsrc, vconst, uni, ipow, acc, work)
            check += acc[0, x - 1]
        else:
            check += out[0, 0, x - 1]
    return check


def pack_blocks(lengths: np.ndarray, block: int = BLOCK) -> tuple[np.ndarray, int]:
    """Greedy split of consecutive spans into blocks of at most max(block, longest span) pixels:
    (offsets (B+1,) int64 span indices, block size used)."""
    lengths = np.asarray(lengths, np.int64)
    size = max(int(block), int(lengths.max()) if lengths.size else 1)
    offsets = [0]
    filled = 0
    for i, n in enumerate(lengths.tolist()):
        if filled + n > size:
            offsets.append(i)
            filled = 0
        filled += n
    offsets.append(lengths.shape[0])
    return np.asarray(offsets, np.int64), size


@dataclass
class Lighting:
    """The shade stage's uniforms for a batch (see shading.lighting for the layout)."""

    lsrc: np.ndarray
    lconst: np.ndarray
    lcol: np.ndarray
    vsrc: int
    vconst: np.ndarray
    uni: np.ndarray
    ipow: int


def batch_lighting(nvec: int) -> Lighting:
    """nvec == 1: directional light and infinite viewer (constants); nvec == 3: point light (L is vector 1)
    and local viewer (V is vector 2). Material as the default scene (Blinn-Phong, shininess 32)."""
    uni = np.array([0.08, 0.035, 0.02, 0.56, 0.245, 0.14, 0.5, 32.0], np.float32)
    lcol = np.ones((1, 3), np.float32)
    if nvec >= 3:
        return Lighting(np.array([1], np.int64), np.zeros((1, 3), np.float32), lcol, 2,
                        np.zeros(3, np.float32), uni, 32)
    ld = np.array([-0.4, 0.5, 0.77], np.float64)
    ld /= np.linalg.norm(ld)
    return Lighting(np.array([-1], np.int64), ld.astype(np.float32).reshape(1, 3), lcol, -1,
                    np.array([0.0, 0.0, 1.0], np.float32), uni, 32)


class SpanBatch:
    """A seeded batch of spans with their end vectors, plus the block buffers a run needs."""

    def __init__(self, name: str, lengths: np.ndarray, nvec: int, seed: int = 0, block: int = BLOCK):
        from ..workload import span_vectors

        self.name = name
        self.nvec = int(nvec)
        self.lengths = np.ascontiguousarray(lengths, np.int64)
        self.a0, self.da = (np.ascontiguousarray(a) for a in span_vectors(self.lengths, self.nvec, seed=seed))
        self.offsets, self.block = pack_blocks(self.lengths, block)
        C = 3 * self.nvec
        maxn = int(self.lengths.max()) if self.lengths.size else 1
        self.out = np.zeros((C, 1, self.block + OVERSHOOT), np.float32)  # span methods may overshoot
        self.tmp = np.zeros((C, 1, maxn + (1 << MAX_K) + 2), np.float32)
        self.acc = np.zeros((3, self.block), np.float32)
        self.work = np.zeros((4, self.block), np.float32)
        self.light = batch_lighting(self.nvec)

    @property
    def pixels(self) -> int:
        return int(self.lengths.sum())

    @property
    def spans(self) -> int:
        return int(self.lengths.shape[0])

    def describe(self) -> dict:
        n = self.lengths
        return {"name": self.name, "spans": self.spans, "pixels": self.pixels, "nvec": self.nvec,
                "block": self.block, "blocks": int(self.offsets.shape[0] - 1),
                "mean_len": float(n.mean()) if n.size else 0.0,
                "min_len": int(n.min()) if n.size else 0, "max_len": int(n.max()) if n.size else 0}

    def check(self, spec) -> float:
        """Run the first block alone through `spec` on a zeroed buffer and return the largest
        | |v| - 1 | over its pixels and vectors (a method that writes nothing gives 1.0)."""
        info = spec.info
        L = self.light
        x = int(self.lengths[:self.offsets[1]].sum())
        self.out[:] = 0.0
        run_span_batch(info.method_id, spec.iparams, info.kind, self.nvec, self.lengths, self.offsets[:2],
                       self.a0, self.da, self.out, self.tmp, False, L.lsrc, L.lconst, L.lcol,
                       L.vsrc, L.vconst, L.uni, L.ipow, self.acc, self.work)
        v = self.out[:, 0, :x].astype(np.float64).reshape(self.nvec, 3, x)
        return float(np.abs(np.sqrt((v * v).sum(axis=1)) - 1.0).max())

    def run(self, spec, shade: bool) -> float:
        """Run the whole batch once through `spec` (a MethodSpec); returns the checksum."""
        info = spec.info
        L = self.light
        return run_span_batch(info.method_id, spec.iparams, info.kind, self.nvec, self.lengths, self.offsets,
                              self.a0, self.da, self.out, self.tmp, bool(shade), L.lsrc, L.lconst, L.lcol,
                              L.vsrc, L.vconst, L.uni, L.ipow, self.acc, self.work)


def short_lengths(pixels: int, seed: int = 0) -> np.ndarray:
    """Spans of seeded ~100-pixel triangles, at least `pixels` pixels in all."""
    from ..workload import triangle_spans

    count = max(1, int(pixels / 100 * 1.02) + 1)
    while True:
        lengths, _ = triangle_spans(count, pixels=100, seed=seed)
        if lengths.sum() >= pixels or count > 10 * pixels:
            return lengths
        count = int(count * 1.1) + 1


def long_lengths(pixels: int, seed: int = 0, lo: int = 64, hi: int = 512) -> np.ndarray:
    """Spans of lo..hi pixels, at least `pixels` pixels in all."""
    from ..workload import long_spans

    count = max(1, int(pixels / ((lo + hi) / 2)) + 1)
    while True:
        lengths = long_spans(count, lo=lo, hi=hi, seed=seed)
        if lengths.sum() >= pixels:
            return lengths
        count = int(count * 1.1) + 1
