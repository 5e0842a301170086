"""Meshes for the renderer: files via trimesh (and an OBJ reader of its own), built-in primitives, normals
by SCENE.md's rules, validation of meshes built by hand, and the draw order.

Modules: `model` (`Mesh`, `build_mesh`), `loader` (files), `primitives` (sphere, torus, teapot), `normals`,
`validate` (checks on a Mesh handed in through the API), `order` (the draw order, cached per mesh).
"""
from __future__ import annotations

import os
from typing import TYPE_CHECKING

from ..errors import MeshError

from .loader import load_mesh_file
from .model import Mesh, bounds, build_mesh
from .primitives import make_primitive

if TYPE_CHECKING:
    from ..scene import MeshRef


def load_mesh(ref: "MeshRef | str | os.PathLike", normals: str = "auto") -> Mesh:
    """Load what a scene's `mesh` names (a file or a built-in primitive), or a mesh file by its path."""
    from ..scene import MeshRef

    if isinstance(ref, (str, os.PathLike)):
        return load_mesh_file(ref, normals)
    if not isinstance(ref, MeshRef):
        raise MeshError(f"mesh: must be a path to a mesh file or a scene's MeshRef, got {type(ref).__name__}")
    if ref.path is not None:
        return load_mesh_file(ref.path, normals)
    return make_primitive(ref.primitive, ref.params, normals=normals)


__all__ = ["Mesh", "bounds", "build_mesh", "load_mesh", "load_mesh_file", "make_primitive"]
