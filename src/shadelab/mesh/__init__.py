"""Meshes for the renderer: files via trimesh, built-in primitives, normals by SCENE.md's rules."""
from .loader import Mesh, bounds, build_mesh, load_mesh, load_mesh_file
from .primitives import make_primitive

__all__ = ["Mesh", "bounds", "build_mesh", "load_mesh", "load_mesh_file", "make_primitive"]
