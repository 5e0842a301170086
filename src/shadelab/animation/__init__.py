"""Moving pictures: turntables of several shading methods side by side, and their temporal error.

    import shadelab
    anim = shadelab.animate(None, "gouraud,phong,binary:k=2", frames=72, motion="light", degrees=360)
    anim.metrics["binary:k=2"]["pops"]
    anim.save("turntable.mp4")

Modules: `motion` (the scene of each frame), `temporal` (the temporal error, measured as frames stream),
`strip` (the tiled frame), `encode` (MP4, WebP, GIF writers), `model` (Animation), `driver` (animate).
The package is `animation`, not `animate`: `shadelab.animate` is the function, and a subpackage of that
name would replace it as the package's attribute once imported.
"""
from .driver import ANIMATE_METHODS, animate
from .encode import ANIMATION_FORMATS, animation_format
from .model import Animation
from .motion import MOTIONS

__all__ = ["ANIMATE_METHODS", "ANIMATION_FORMATS", "Animation", "MOTIONS", "animate", "animation_format"]
