"""Scene files (version 1, SCENE.md beside the repository): the model, parsing and validation, the built-in
default scene, and scenes framed for a mesh.

    load_scene(path) -> Scene        Scene.from_dict(d, base_dir)       default_scene()
    scene.to_dict()                  scene.with_image_size(w, h)        scene.with_camera(...)

Modules: `model` (`Scene`), `values` (constants, limits and the checks of single values),
`parts` (the dataclasses of a scene's parts), `parse` (JSON -> the fields of a Scene, every error naming
its key path), `load` (load_scene, parse_scene), `defaults` (the built-in teapot scene),
`framing` (a camera framing a mesh's bounding box; views on a sphere; orbits).
This package imports no mesh code (the mesh package depends on it, not the other way round).
"""
from .defaults import default_scene, default_scene_dict
from .model import Camera, ImageSpec, Light, Material, MeshRef, Scene, Transform
from .load import load_scene, parse_scene
from .values import (INTERPOLATIONS, LIGHT_TYPES, MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE, MESH_EXTENSIONS, NORMALS_MODES,
                     PRIMITIVE_DEFAULTS, VIEWERS, primitive_params)
from ..errors import SceneError

__all__ = ["Camera", "ImageSpec", "INTERPOLATIONS", "LIGHT_TYPES", "Light", "MAX_IMAGE_PIXELS", "MAX_IMAGE_SIDE",
           "MESH_EXTENSIONS", "Material", "MeshRef", "NORMALS_MODES", "PRIMITIVE_DEFAULTS", "Scene", "SceneError",
           "Transform", "VIEWERS", "default_scene", "default_scene_dict", "load_scene", "parse_scene",
           "primitive_params"]
