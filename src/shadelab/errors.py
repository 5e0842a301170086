"""Errors that shadelab raises for bad input: each message names the key, file or value at fault."""


class ShadelabError(ValueError):
    """Base class: every bad-input error is a ValueError with a one-line message."""


class SceneError(ShadelabError):
    """A scene file or dict is malformed: the message starts with the key path, e.g. `camera.near: ...`."""


class MeshError(ShadelabError):
    """A mesh file is missing, unreadable, empty or has no usable triangles: the message names the file."""


class MethodSpecError(ShadelabError):
    """A span-method spec string (`NAME[:key=value,...]`) names an unknown method or a bad parameter."""


class ShadelabWarning(UserWarning):
    """Base class: input that is used, with a documented fallback, after one line saying what was done."""


class SceneWarning(ShadelabWarning):
    """A scene that is valid but will not render as its author likely means (e.g. camera.far / camera.near
    so large that float32 depth cannot separate surfaces): the message starts with the key path."""


class MeshWarning(ShadelabWarning):
    """A mesh file read with a documented fallback (e.g. normal indices without normals ignored, a face line
    of fewer than 3 vertices skipped): the message names the file and what was ignored."""


class CacheWarning(ShadelabWarning):
    """The kernel cache folder (`SHADELAB_CACHE_DIR`) cannot be used as it is: the message names it, says
    why and what happens instead (kernels compiled in memory for the run)."""
