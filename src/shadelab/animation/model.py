"""`Animation`: what `shadelab.animate` made: the metrics per method, the frames (when kept), the file.

    anim = shadelab.animate(None, "gouraud,phong,binary:k=2", frames=72)
    anim.metrics["gouraud"]["pops"]        # temporal error figures per method spec (animation.temporal)
    anim.frames["phong"].shape             # (T, H, W, 3) uint8, each method's frames
    anim.strip.shape                       # (T, H', W', 3) uint8, the tiled frames that are encoded
    anim.save("turntable.mp4")             # .mp4, .webp or .gif by extension
    anim                                   # in Jupyter: plays inline
"""
from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..jsonutil import to_jsonable

@dataclass
class Animation:
    """methods:    the tiled method specs, in order (the reference is among them only when listed);
    reference:  the spec every method is measured against;
    metrics:    {spec: {"canonical", temporal_mean, temporal_p99, temporal_max, pops, temporal_pixels,
                max_levels_per_frame (T), pops_per_frame (T - 1)}}; temporal figures None unless the
                motion is "light";
    frames:     {spec: (T, H, W, 3) uint8} or None (not kept); strip: (T, H', W', 3) uint8 or None;
    angles:     each frame's angle in degrees; size: the tiled frame's (width, height);
    path:       the file written while rendering (None when none was asked for);
    seconds:    render (the renderer's calls), total (rendering, measuring, tiling and encoding),
                frames_per_second (tiled frames per second of total).
    """

    methods: list[str]
    reference: str
    motion: str
    degrees: float
    fps: float
    angles: list[float]
    frame_size: tuple[int, int]
    size: tuple[int, int]
    error: bool
    metrics: dict[str, dict]
    frames: dict[str, np.ndarray] | None = None
    strip: np.ndarray | None = None
    path: Path | None = None
    notes: list[str] = field(default_factory=list)
    scene: Any = None
    seconds: dict = field(default_factory=dict)
    #: `animate` with this animation's arguments (set by it), for `save` when the frames were not kept
    _rerender: Any = field(default=None, repr=False)

    @property
    def n_frames(self) -> int:
        return len(self.angles)

    def save(self, path) -> Path:
        """Write the tiled frames to `path` (.mp4, .webp or .gif); frames that were not kept are rendered
        again (the same images: rendering is deterministic)."""
        from .encode import AnimationWriter, animation_format

        animation_format(path)
        if self.strip is None:
            return self._rerender(keep_frames=False, output=path, progress=False).path
        with AnimationWriter(path, self.size, self.fps) as w:
            for f in self.strip:
                w.append(f)
        return w.path

    def encoded(self, ext: str = ".mp4") -> bytes:
        """The animation as the bytes of a file of that format."""
        with tempfile.TemporaryDirectory(prefix="shadelab-anim-") as d:
            return self.save(Path(d) / f"animation{ext}").read_bytes()

    def to_json(self) -> dict:
        """The settings and metrics (what `shadelab animate --metrics-json` writes)."""
        return to_jsonable({
            "reference": self.reference, "motion": self.motion, "degrees": self.degrees, "frames": self.n_frames,
            "fps": self.fps, "angles_deg": self.angles, "frame_size": list(self.frame_size),
            "tiled_size": list(self.size), "error_tiles": self.error, "file": str(self.path) if self.path else None,
            "metrics_source": "shadelab.animation.temporal", "notes": self.notes, "seconds": self.seconds,
            "methods": self.metrics,
        })

    def _repr_html_(self) -> str:
        from ..report.html import animation_html

        return animation_html(self.encoded(".mp4"), self)

    def __repr__(self) -> str:
        return (f"Animation(methods={self.methods!r}, reference={self.reference!r}, motion={self.motion!r}, "
                f"frames={self.n_frames}, size={self.size[0]}x{self.size[1]})")
