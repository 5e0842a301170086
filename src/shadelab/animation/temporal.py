"""Temporal error: how much more (or less) a method's image changes from frame to frame than the
reference's, measured while the frames stream past (no frame is kept).

With I_m(t) a method's 8-bit frame t and D_m(t) = I_m(t) - I_m(t-1) its change, the temporal error of a
pixel is |D_m(t) - D_ref(t)| in levels (the largest of R, G, B), over the pixels covered by both methods
in both frames (docs/methods.md). Since D_m - D_ref = e(t) - e(t-1), with e = I_m - I_ref the signed
error image, only e of the previous frame is kept. The errors are whole levels (0..510), so a histogram
gives the exact mean and percentiles without keeping the pixels.

It means something only where pixel (x, y) shows the same surface point in every frame: the light
motion. The per-frame spatial error (largest |I_m - I_ref|, `shadelab.metrics.level_map`) is meaningful
for any motion.
"""
from __future__ import annotations

import numpy as np

from ..metrics import largest_channel, level_map

#: A pixel "pops" in a frame when its temporal error exceeds this many levels.
POP_LEVELS = 8
_BINS = 511  # |difference of two signed 8-bit differences| <= 510


class TemporalError:
    """Accumulates one method's errors against the reference, frame by frame (`add`), then `result()`.

    temporal: False for motions whose pixels do not correspond (camera, object): only the per-frame
    spatial error is kept."""

    def __init__(self, temporal: bool = True):
        self.temporal = temporal
        self.hist = np.zeros(_BINS, np.int64)
        self.max_levels_per_frame: list[int] = []
        self.pops_per_frame: list[int] = []
        self._prev_err: np.ndarray | None = None
        self._prev_mask: np.ndarray | None = None

    def add(self, rgb: np.ndarray, ref_rgb: np.ndarray, mask: np.ndarray, levels: np.ndarray | None = None) -> None:
        """The next frame: the method's and the reference's (H, W, 3) uint8 images, the pixels covered by
        both, and (if already computed) `level_map(rgb, ref_rgb)`."""
        if levels is None:
            levels = level_map(rgb, ref_rgb)
        self.max_levels_per_frame.append(int(levels[mask].max(initial=0)))
        if not self.temporal:
            return
        err = rgb.astype(np.int16)
        err -= ref_rgb
        if self._prev_err is not None:
            both = mask & self._prev_mask
            change = largest_channel(np.abs(err - self._prev_err))
            change[~both] = 0
            moved = change[change != 0]  # most pixels change as the reference's do: count those at once
            counts = np.bincount(moved, minlength=_BINS)
            counts[0] += int(np.count_nonzero(both)) - moved.size
            self.hist += counts
            self.pops_per_frame.append(int(counts[POP_LEVELS + 1:].sum()))
        self._prev_err, self._prev_mask = err, mask

    def result(self) -> dict:
        """temporal_mean, temporal_p99, temporal_max (levels), pops (pixel-frames over POP_LEVELS),
        temporal_pixels (pixel-frames measured), and the per-frame series max_levels_per_frame (T values)
        and pops_per_frame (T - 1 values, frame t against t - 1). Temporal figures are None when not
        measured."""
        n = int(self.hist.sum())
        out = {"temporal_mean": None, "temporal_p99": None, "temporal_max": None, "pops": None,
               "temporal_pixels": n if self.temporal else None,
               "max_levels_per_frame": list(self.max_levels_per_frame),
               "pops_per_frame": list(self.pops_per_frame) if self.temporal else None}
        if self.temporal and n:
            v = np.arange(_BINS)
            out.update(temporal_mean=float((v * self.hist).sum() / n),
                       temporal_p99=hist_percentile(self.hist, 99.0),
                       temporal_max=int(v[self.hist > 0].max()),
                       pops=int(self.hist[POP_LEVELS + 1:].sum()))
        return out


def hist_percentile(hist: np.ndarray, q: float) -> float:
    """The q-th percentile of the values counted in `hist` (value i counted hist[i] times), as
    `np.percentile` computes it on the values themselves (linear interpolation)."""
    cum = np.cumsum(hist)
    n = int(cum[-1])
    pos = (n - 1) * q / 100.0
    lo = int(np.floor(pos))
    hi = min(lo + 1, n - 1)
    a = int(np.searchsorted(cum, lo, side="right"))  # the value at sorted index lo
    b = int(np.searchsorted(cum, hi, side="right"))
    return float(a + (pos - lo) * (b - a))
