"""shadelab: a software scanline renderer for comparing shading methods (image, accuracy, op counts, speed)."""
from .errors import MeshError, MethodSpecError, SceneError, ShadelabError
from .frame import Frame

__version__ = "0.1.0"


def __getattr__(name):
    # Lazy: importing shadelab must not compile numba kernels or import trimesh until they are used.
    if name in ("render",):
        from .renderer import render
        return render
    if name in ("load_scene", "Scene", "default_scene"):
        from . import scene
        return getattr(scene, name)
    if name == "compare":
        from .metrics import compare
        return compare
    if name in ("compare_methods", "Comparison"):
        from . import report
        return getattr(report, name)
    if name in ("ops", "scene", "mesh", "metrics", "report", "bench", "gl", "workload"):
        import importlib
        return importlib.import_module(f".{name}", __name__)
    if name in ("methods", "parse_method", "METHODS"):
        from .spans import registry
        return {"methods": registry.METHODS, "parse_method": registry.parse_method,
                "METHODS": registry.METHODS}[name]
    raise AttributeError(f"module 'shadelab' has no attribute {name!r}")


__all__ = ["Frame", "MeshError", "MethodSpecError", "SceneError", "ShadelabError", "render", "load_scene",
           "Scene", "default_scene", "parse_method", "compare", "compare_methods", "Comparison"]
