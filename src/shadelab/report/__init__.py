"""Side-by-side comparison of shading methods: frames, accuracy against a reference, heat maps, a grid
and one self-contained HTML page.

    from shadelab.report import compare_methods
    cmp = compare_methods(scene, ["gouraud", "phong", "binary:k=2,tail=exact"])
    cmp.metrics["gouraud"]["level_max"]
    cmp.to_html("shadelab-compare")      # -> Path to index.html
"""
from .comparison import (DEFAULT_METHODS, Comparison, available_defaults, compare_methods, error_levels,
                         angle_error_deg, safe_name, split_methods)

__all__ = ["DEFAULT_METHODS", "Comparison", "available_defaults", "compare_methods", "error_levels",
           "angle_error_deg", "safe_name", "split_methods"]
