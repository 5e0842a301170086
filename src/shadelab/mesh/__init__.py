"""Meshes for the renderer: files via trimesh (and an OBJ reader of its own), built-in primitives, normals
by SCENE.md's rules, validation of meshes built by hand, and the draw order.

Modules: `model` (`Mesh`, `build_mesh`), `loader` (files), `primitives` (sphere, torus, teapot), `normals`,
`validate` (checks on a Mesh handed in through the API), `order` (the draw order, cached per mesh).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from .loader import load_mesh_file
from .model import Mesh, bounds, build_mesh
from .primitives import make_primitive

if TYPE_CHECKING:
    from ..scene import MeshRef


def load_mesh(ref: "MeshRef", normals: str = "auto") -> Mesh:
    """Load what a scene's `mesh` names: a file or a built-in primitive."""
    if ref.path is not None:
        return load_mesh_file(ref.path, normals)
    return make_primitive(ref.primitive, ref.params, normals=normals)


__all__ = ["Mesh", "bounds", "build_mesh", "load_mesh", "load_mesh_file", "make_primitive"]
