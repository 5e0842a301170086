"""Errors that shadelab raises for bad input: each message names the key, file or value at fault."""


class ShadelabError(ValueError):
    """Base class: every bad-input error is a ValueError with a one-line message."""


class SceneError(ShadelabError):
    """A scene file or dict is malformed: the message starts with the key path, e.g. `camera.near: ...`."""


class MeshError(ShadelabError):
    """A mesh file is missing, unreadable, empty or has no usable triangles: the message names the file."""


class MethodSpecError(ShadelabError):
    """A span-method spec string (`NAME[:key=value,...]`) names an unknown method or a bad parameter."""
