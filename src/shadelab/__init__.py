"""shadelab: a software scanline renderer for comparing shading methods (image, accuracy, op counts, speed).

    import shadelab
    frame = shadelab.render("examples/bunny.json", "binary:k=2,tail=exact")   # a Frame of numpy arrays
    with shadelab.Renderer("examples/bunny.json") as r: ...                    # many frames, one mesh
    shadelab.compare(frame, shadelab.render("examples/bunny.json", "phong"))   # accuracy figures
    shadelab.compare_methods(scene, ["gouraud", "phong", "binary:k=2"]).to_html("report/")
    shadelab.animate(scene, "gouraud,phong,binary:k=2", frames=72).save("turntable.mp4")
    shadelab.widget(scene, methods=["phong", "binary"])   # in a notebook: the live viewer (the notebook extra)

Importing shadelab compiles nothing and imports neither numba nor trimesh: every name below is loaded on
first use.
"""
from .errors import (CacheWarning, MeshError, MeshWarning, MethodSpecError, SceneError, SceneWarning, ShadelabError,
                     ShadelabWarning)
from .frame import Frame, FrameStats

__version__ = "0.2.0"

#: public name -> (module, attribute); attribute None: the module itself
_LAZY = {
    "render": ("renderer", "render"), "Renderer": ("renderer", "Renderer"),
    "load_scene": ("scene", "load_scene"), "Scene": ("scene", "Scene"), "default_scene": ("scene", "default_scene"),
    "load_mesh": ("mesh", "load_mesh"), "Mesh": ("mesh", "Mesh"),
    "compare": ("metrics", "compare"), "image_diff": ("metrics", "image_diff"),
    "compare_methods": ("report", "compare_methods"), "Comparison": ("report", "Comparison"),
    "animate": ("animation", "animate"), "Animation": ("animation", "Animation"),
    "parse_method": ("spans.registry", "parse_method"), "split_methods": ("spans.registry", "split_methods"),
    "METHODS": ("spans.registry", "METHODS"), "methods": ("spans.registry", "methods_table"),
    "BACKENDS": ("backends", "BACKENDS"),
    "ops": ("ops", None), "scene": ("scene", None), "mesh": ("mesh", None), "metrics": ("metrics", None),
    "report": ("report", None), "animation": ("animation", None), "bench": ("bench", None),
    "backends": ("backends", None),
    "workload": ("workload", None), "spans": ("spans", None),
    "widget": ("viewer.widget", "widget"),  # needs the notebook extra (anywidget)
}


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module 'shadelab' has no attribute {name!r}")
    import importlib

    module, attr = _LAZY[name]
    mod = importlib.import_module(f".{module}", __name__)
    return mod if attr is None else getattr(mod, attr)


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__all__ = ["Animation", "CacheWarning", "MeshWarning", "ShadelabWarning", "Frame", "FrameStats", "MeshError", "MethodSpecError", "SceneError", "SceneWarning",
           "ShadelabError", "Comparison", "Mesh", "METHODS", "Renderer", "Scene", "animate", "compare",
           "compare_methods", "default_scene", "image_diff", "load_mesh", "load_scene", "parse_method", "render",
           "split_methods"]
