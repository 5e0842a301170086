"""The normalization suite's workload: a batch of spans run through a method exactly as the renderer runs it.

`run_span_batch` is one numba kernel. It walks the batch in blocks of about `BLOCK` pixels (so the block
stays in L1/L2) and hands each block to `shading.stage.shade_row` (the function the band kernel runs for
every row: fill the spans, normalise for RAW methods, light), writing into a contiguous SoA block `out`
of shape (3*nvec, 1, block). Without `shade` it stops after the normalisation: the lighting is then given
no pixels. The kernel returns a checksum (one value per block) and writes caller-visible arrays, so none
of the work is dead code.

`SeededSpans` holds the inputs (lengths, block offsets, a0, da from `shadelab.workload`) and the scratch; the
lighting comes from `shading.lighting.standard_scene`, the scene the operation counter uses too.
"""
from __future__ import annotations

import numpy as np

from .._jit import kernel
from ..shading.lighting import lighting_for, normalize_range, standard_scene
from ..shading.stage import OVERSHOOT, StageScratch, no_runs, shade_row
from ..shading import stage
from ..spans import batch as spb
from ..spans.dispatch import fill_function
from ..spans.registry import METHODS, Kind

BLOCK = 2048  # pixels per block: 9 planes x 2048 x 4 B = 72 KiB of G-buffer, in L2
RAW = int(Kind.RAW)


@kernel
def run_span_batch(fill, kind, params, lengths, offsets, a0, da, out, light, scratch, shade):
    """Run spans offsets[b]..offsets[b+1]-1 of each block b through the shading stage with the method's
    loop `fill` (a function value, `spans.dispatch`) of kind `kind` (lit only with `shade`). Returns a
    float64 checksum of the outputs."""
    check = 0.0
    nb = offsets.shape[0] - 1
    most = 1
    for b in range(nb):
        most = max(most, offsets[b + 1] - offsets[b])
    # first pixels and rows of one block's spans: block-sized scratch, as the renderer's per-row arrays
    # (full-length arrays would add ~16 bytes of memory traffic per span that the renderer never has)
    xs = np.empty(most, np.int64)
    rows = np.zeros(most, np.int64)
    none = no_runs(xs)
    for b in range(nb):
        s0, s1 = offsets[b], offsets[b + 1]
        x = 0
        for s in range(s0, s1):
            xs[s - s0] = x
            x += lengths[s]
        batch = spb.SpanBatch(s1 - s0, lengths[s0:s1], xs, rows, a0[s0:s1], da[s0:s1])
        if shade:
            shade_row(fill, kind, params, batch, none, out, 0, 0, x, light, scratch)
            if x > 0:
                check += scratch.acc[0, x - 1]
        else:
            # the stage without its lighting: fill, and the normalisation a RAW method needs
            shade_row(fill, kind, params, batch, none, out, 0, 0, 0, light, scratch)
            if x > 0:
                if kind == RAW:
                    normalize_range(out, light.nvec, 0, 0, x)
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


def stage_scratch(C: int, width: int, na: int, longest: int) -> StageScratch:
    """The shading stage's scratch for a G-buffer of C planes and rows of `width` pixels."""
    return stage.stage_scratch(C, width, na, longest, max(m.scratch for m in METHODS.values()), False)


class SeededSpans:
    """A seeded batch of spans with their end vectors, plus the block buffers a run needs."""

    def __init__(self, name: str, lengths: np.ndarray, nvec: int, seed: int = 0, block: int = BLOCK):
        from ..workload import span_vectors

        self.name = name
        self.nvec = int(nvec)
        if self.nvec not in (1, 3):
            raise ValueError(f"nvec must be 1 (N) or 3 (N, L, V), got {nvec}")
        self.lengths = np.ascontiguousarray(lengths, np.int64)
        self.a0, self.da = (np.ascontiguousarray(a) for a in span_vectors(self.lengths, self.nvec, seed=seed))
        self.offsets, self.block = pack_blocks(self.lengths, block)
        C = 3 * self.nvec
        maxn = int(self.lengths.max()) if self.lengths.size else 1
        self.out = np.zeros((C, 1, self.block + OVERSHOOT), np.float32)  # span methods may overshoot
        self.scratch = stage_scratch(C, self.block, self.a0.shape[1], maxn)
        self.light = lighting_for(standard_scene("N" if self.nvec == 1 else "NLV"))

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

    def _run(self, spec, offsets, shade: bool) -> float:
        return run_span_batch(fill_function(spec), int(spec.info.kind), spec.iparams, self.lengths, offsets,
                              self.a0, self.da, self.out, self.light, self.scratch, bool(shade))

    def check(self, spec) -> float:
        """Run the first block alone through `spec` on a zeroed buffer and return the largest
        | |v| - 1 | over its pixels and vectors (a method that writes nothing gives 1.0)."""
        x = int(self.lengths[:self.offsets[1]].sum())
        self.out[:] = 0.0
        self._run(spec, self.offsets[:2], False)
        v = self.out[:, 0, :x].astype(np.float64).reshape(self.nvec, 3, x)
        return float(np.abs(np.sqrt((v * v).sum(axis=1)) - 1.0).max())

    def run(self, spec, shade: bool) -> float:
        """Run the whole batch once through `spec` (a MethodSpec); returns the checksum."""
        return self._run(spec, self.offsets, shade)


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
