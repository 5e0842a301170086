"""How `binary` cuts a span into segments, shared by its two layouts (`binary`, `binary_soa`).

Segments of S = 2^k pixels start at the span's first pixel; with the exact tail the rest of the span is
covered by the largest powers of two that fit, each ending on the span. The raw segment ends follow by
repeated addition of the segment's DDA step (S dN, or 2^kk dN for a tail segment).
"""
import numpy as np

from .._jit import kernel


@kernel(stage="interpolate")
def scale3(x, y, z, s):
    """The DDA increment over a segment, S dN: 3 multiplications (once per span, or per tail segment)."""
    return x * s, y * s, z * s


@kernel
def segment_size(L0, last, S, k, tail):
    """Depth and size of the segment that starts at span pixel L0 (integers only: no counted work)."""
    if L0 + S > last and tail != 0:
        size = 1
        kk = 0
        while size + size <= last - L0:
            size += size
            kk += 1
        return kk, size
    return k, S


@kernel(stage="normalize")
def plan_segment(L0, last, S, k, tail, dx, dy, dz, Dx, Dy, Dz):
    """Depth, size and DDA step of the segment starting at L0 (Dx..: the full segments' step S dN)."""
    kk, size = segment_size(L0, last, S, k, tail)
    if size != S:  # only the exact tail's segments are smaller
        ex, ey, ez = scale3(dx, dy, dz, np.float32(size))
        return kk, size, ex, ey, ez
    return kk, size, Dx, Dy, Dz
