"""The scene model: typed, frozen dataclasses with SCENE.md's defaults (version 1).

A `Scene` is always valid: it is made by `Scene.from_dict` / `load_scene` (which check every key), or by
its `with_*` methods (which check what they change). Renderers read it, never a dict.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .parse import scene_fields
from .parts import Camera, ImageSpec, Light, Material, MeshRef, Transform
from .values import check_image_size, integer


@dataclass(frozen=True)
class Scene:
    """A validated scene. `source` is the file it came from (not part of equality)."""

    mesh: MeshRef
    transform: Transform
    normals: str
    camera: Camera
    image: ImageSpec
    ambient: Vec3
    lights: tuple[Light, ...]
    material: Material
    viewer: str
    interpolation: str
    source: Path | None = field(default=None, compare=False)

    @classmethod
    def from_dict(cls, d: dict, base_dir: Path | str | None = None) -> Scene:
        """Validate a parsed scene; relative mesh paths resolve against `base_dir` (else the cwd)."""
        return cls(**scene_fields(d, Path(base_dir) if base_dir is not None else Path.cwd()))

    def to_dict(self) -> dict:
        """JSON-able version-1 dict with every default written out; `from_dict` gives this scene back."""
        if self.mesh.path is not None:
            mesh: dict[str, Any] = {"path": str(self.mesh.path)}
        else:
            mesh = {"primitive": self.mesh.primitive}
            mesh.update({k: v for k, v in self.mesh.params.items() if v is not None})
        lights = []
        for li in self.lights:
            ld: dict[str, Any] = {"type": li.type}
            if li.type == "point":
                ld["position"] = list(li.position)
            else:
                ld["direction"] = list(li.direction)
            ld["color"] = list(li.color)
            lights.append(ld)
        c, im, m, t = self.camera, self.image, self.material, self.transform
        return {
            "version": 1,
            "mesh": mesh,
            "transform": {"scale": list(t.scale), "rotate_deg": list(t.rotate_deg),
                          "translate": list(t.translate)},
            "normals": self.normals,
            "camera": {"eye": list(c.eye), "target": list(c.target), "up": list(c.up),
                       "fov_y_deg": c.fov_y_deg, "near": c.near, "far": c.far},
            "image": {"width": im.width, "height": im.height, "background": list(im.background)},
            "ambient": list(self.ambient),
            "lights": lights,
            "material": {"color": list(m.color), "ka": m.ka, "kd": m.kd, "ks": m.ks,
                         "shininess": m.shininess},
            "viewer": self.viewer,
            "interpolation": self.interpolation,
        }

    def with_image_size(self, width: int | None, height: int | None) -> Scene:
        """A copy with a new image size (None keeps that side), checked like the file's `image`."""
        w = self.image.width if width is None else integer(width, "image.width", min_value=1)
        h = self.image.height if height is None else integer(height, "image.height", min_value=1)
        check_image_size(w, h)
        return replace(self, image=replace(self.image, width=w, height=h))

    def with_changes(self, **sections: Any) -> Scene:
        """A copy with whole top-level sections replaced by their JSON form, validated as a scene file is:
        `scene.with_changes(camera={...}, lights=[...])` (the keys of SCENE.md; a section not given keeps
        this scene's). Use `with_camera` and friends to change single keys."""
        d = self.to_dict()
        d.update(sections)
        return replace(Scene.from_dict(d), source=self.source)

    def with_camera(self, **changes: Any) -> Scene:
        """A copy with some camera keys changed (eye, target, up, fov_y_deg, near, far), validated."""
        return self.with_changes(camera={**self.to_dict()["camera"], **_jsonable(changes)})

    def with_transform(self, **changes: Any) -> Scene:
        """A copy with some transform keys changed (scale, rotate_deg, translate), validated."""
        return self.with_changes(transform={**self.to_dict()["transform"], **_jsonable(changes)})

    def with_lights(self, lights: list) -> Scene:
        """A copy with these lights (dicts as in a scene file), validated."""
        return self.with_changes(lights=_jsonable(list(lights)))


def _jsonable(x):
    """numpy arrays and scalars in `x` as lists and floats (what the scene checks accept)."""
    import numpy as np

    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return x
