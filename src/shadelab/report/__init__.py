"""Side-by-side comparison of shading methods: frames, accuracy against a reference, heat maps, a grid
and one self-contained HTML page.

    from shadelab.report import compare_methods
    cmp = compare_methods(scene, ["gouraud", "phong", "binary:k=2,tail=exact"])
    cmp.metrics["gouraud"]["level_max"]
    cmp.to_html("shadelab-compare")      # -> Path to index.html

Modules: `driver` (compare_methods), `model` (Comparison), `names` (file names), `opcounts` (operation
counts per pixel), `grid`, `heatmap`, `html` (the page and its files).
"""
from .driver import compare_methods
from .model import Comparison
from .names import safe_name

__all__ = ["Comparison", "compare_methods", "safe_name"]
