"""`Comparison`: frames of one scene rendered by several methods, with their accuracy against a reference.

`to_html(dir)` writes the PNGs, heat maps, the grid, `metrics.json` and `index.html` (see `report.html`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ShadelabError
from ..frame import Frame
from ..jsonutil import to_jsonable
from ..metrics import angle_map_deg, compare, level_map
from .names import safe_name


@dataclass
class Comparison:
    """frames:    {spec: Frame} in the order given (the reference is among them);
    metrics:   {spec: {the fields of shadelab.compare..., "frame_seconds", "raster_shade_seconds",
               "method_ns_per_px" (the method's own thread time in the frame), "canonical", "ops_per_pixel"?}};
    reference: the spec every frame is measured against;
    notes:     lines about what was merged or left out (shown on the page and in metrics.json);
    backend:   the OpenGL cross-check, when asked for ({method: agreement figures});
    animation: an `Animation` of the same methods (`add_animation`), shown on the page with its temporal
               error, whose figures are added to `metrics`.
    """

    frames: dict[str, Frame]
    metrics: dict[str, dict]
    reference: str
    scene: Any = None
    notes: list[str] = field(default_factory=list)
    ops_note: str | None = None
    backend: dict[str, dict] | None = None
    backend_frames: dict[str, Frame] = field(default_factory=dict)
    animation: Any = None

    @classmethod
    def from_frames(cls, frames: dict[str, Frame], reference: str, scene=None, notes=None) -> Comparison:
        """Measure already rendered frames against `frames[reference]`."""
        if reference not in frames:
            raise ShadelabError(f"compare: reference {reference!r} is not among the frames")
        ref = frames[reference]
        metrics = {}
        for spec, fr in frames.items():
            m = compare(fr, ref)
            secs = fr.stats.seconds if fr.stats is not None else None
            m["frame_seconds"] = secs.total if secs else None
            m["raster_shade_seconds"] = secs.raster_shade if secs else None
            m["method_ns_per_px"] = fr.stats.method_ns_per_px if fr.stats is not None else None
            m["canonical"] = fr.method
            metrics[spec] = m
        return cls(frames=dict(frames), metrics=metrics, reference=reference, scene=scene, notes=list(notes or []))

    # ------------------------------------------------------------------ per-pixel maps

    def error_map(self, spec: str) -> np.ndarray:
        """(H, W) colour error of `spec` against the reference in 8-bit levels (largest channel)."""
        return level_map(self.frames[spec], self.frames[self.reference]).astype(np.float32)

    def angle_map(self, spec: str) -> np.ndarray | None:
        """(H, W) normal angle error in degrees (NaN outside), None without normals."""
        return angle_map_deg(self.frames[spec], self.frames[self.reference])

    def file_names(self) -> dict[str, str]:
        """{spec: safe file stem}, stable for this comparison."""
        taken: set[str] = set()
        return {s: safe_name(s, taken) for s in self.frames}

    def grid_image(self):
        """The grid (PIL image): every method side by side, labelled, with enlarged crops below."""
        from .grid import make_grid

        return make_grid(self)

    # ------------------------------------------------------------------ extras

    def add_ops(self) -> None:
        """Add operation counts per pixel (from shadelab.ops) to every method's metrics."""
        from .opcounts import ops_per_pixel

        counts, self.ops_note = ops_per_pixel([m["canonical"] for m in self.metrics.values()])
        for m in self.metrics.values():
            m["ops_per_pixel"] = counts[m["canonical"]]

    def add_animation(self, anim) -> None:
        """Show `anim` (a `shadelab.animate` result of these methods) on the page, and add each method's
        temporal figures and per-frame series to its metrics (methods the animation lacks get none)."""
        self.animation = anim
        for spec, m in self.metrics.items():
            t = anim.metrics.get(spec)
            if t is not None:
                m.update({k: v for k, v in t.items() if k != "canonical"})

    def run_backend_check(self, methods=("phong", "gouraud"), mesh=None) -> dict:
        """Render `methods` with the OpenGL backend too and measure its agreement with the software frames
        (`shadelab.metrics.image_diff`). Raises ShadelabError with the backend's reason when unavailable."""
        from ..metrics import image_diff
        from ..renderer import Renderer

        if self.scene is None:
            raise ShadelabError("backend check: this comparison has no scene to render")
        self.backend = {}
        with Renderer(self.scene, mesh=mesh, backend="opengl") as gl:
            for m in methods:
                sw = self._software_frame(m, gl.mesh)
                glf = gl.render(m)
                res = image_diff(sw, glf)
                res["device"] = glf.stats.device
                self.backend[m] = res
                self.backend_frames[m] = glf
                self.backend_frames[f"software:{m}"] = sw
        return self.backend

    def _software_frame(self, method: str, mesh) -> Frame:
        from ..renderer import render
        from ..spans.registry import parse_method

        canon = str(parse_method(method))
        for fr in self.frames.values():
            if fr.method == canon:
                return fr
        return render(self.scene, canon, mesh=mesh)

    # ------------------------------------------------------------------ output

    def to_json(self) -> dict:
        """What metrics.json holds."""
        from .html import scene_summary

        return to_jsonable({
            "reference": self.reference,
            "scene": scene_summary(self.scene, self.frames[self.reference]),
            "metrics_source": "shadelab.metrics.compare",
            "ops_per_pixel_basis": self.ops_note,
            "notes": self.notes,
            "methods": self.metrics,
            "backend_check": self.backend,
            "animation": None if self.animation is None else
            {k: v for k, v in self.animation.to_json().items() if k != "methods"},
        })

    def to_html(self, directory: str | Path = "shadelab-compare", bench: str | Path | None = None,
                bench_plot: str | Path | None = None) -> Path:
        """Write every PNG, metrics.json and index.html into `directory`; return the page's path."""
        from .html import write_report

        return write_report(self, Path(directory), bench=bench, bench_plot=bench_plot)

    def _repr_html_(self) -> str:
        from .html import notebook_html

        return notebook_html(self)

    def __repr__(self) -> str:
        return f"Comparison(reference={self.reference!r}, methods={list(self.frames)})"
