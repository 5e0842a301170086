"""The built-in default scene: what `shadelab render` draws without a scene file (the shipped teapot)."""
from __future__ import annotations

from pathlib import Path

from .model import Scene


def default_scene_dict() -> dict:
    """The built-in teapot scene as a JSON-able dict (what `shadelab scene --default` prints).

    Framing was computed once from the teapot primitive's bounding box (size 1: x in [-1, 1],
    y in [-0.51, 0.51], z in [-0.62, 0.62]): it spans about 69% of the 512 x 512 image's width,
    centred, seen slightly from above; the light is up-left-front so the highlight sits on the body.
    """
    return {
        "version": 1,
        "mesh": {"primitive": "teapot", "size": 1.0},
        "transform": {"scale": [1.0, 1.0, 1.0], "rotate_deg": [0.0, -30.0, 0.0],
                      "translate": [0.0, 0.0, 0.0]},
        "normals": "auto",
        "camera": {"eye": [0.12, 0.95, 3.4], "target": [0.12, -0.05, 0.0], "up": [0.0, 1.0, 0.0],
                   "fov_y_deg": 40.0, "near": 0.1, "far": 100.0},
        "image": {"width": 512, "height": 512, "background": [0.05, 0.05, 0.08]},
        "ambient": [1.0, 1.0, 1.0],
        "lights": [{"type": "point", "position": [-3.0, 4.0, 5.0], "color": [1.0, 1.0, 1.0]}],
        "material": {"color": [0.8, 0.35, 0.2], "ka": 0.1, "kd": 0.7, "ks": 0.5, "shininess": 40.0},
        "viewer": "local",
        "interpolation": "perspective",
    }


def default_scene() -> Scene:
    """The built-in teapot scene, validated."""
    return Scene.from_dict(default_scene_dict(), Path.cwd())
