"""Scenes from files and dicts: `load_scene(path)` and `parse_scene(d, base_dir)` (what `Scene.from_dict` does,
with the base folder given)."""
from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path
from typing import Any

from ..errors import SceneError
from ..textfile import read_text
from .model import Scene
from .parse import scene_fields
from .values import MESH_EXTENSIONS, json_int


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene JSON file; every error names the file (and the key).

    The file is UTF-8 with or without a byte-order mark; a key given twice in one object is an error (JSON
    parsers keep the last one silently); an integer too long for Python to convert names its key."""
    if not isinstance(path, (str, os.PathLike)):
        raise SceneError(f"path: must be a str or os.PathLike naming a scene file, got {type(path).__name__}")
    p = Path(path).expanduser().resolve()
    if p.suffix.lower() in MESH_EXTENSIONS:
        raise SceneError(f"{p}: a mesh file, not a scene file (shadelab.render and `shadelab render` frame a "
                         f"mesh file themselves)")
    text = read_text(p, SceneError, "scene file")
    try:
        d = json.loads(text, object_pairs_hook=_JSONObject.from_pairs, parse_int=json_int)
    except json.JSONDecodeError as e:
        raise SceneError(f"{p}: invalid JSON at line {e.lineno}, column {e.colno}: {e.msg}") from None
    try:
        twice = _JSONObject.find_duplicate(d)
        if twice is not None:
            raise SceneError(f"{twice}: given twice (a key may appear once in an object)")
        scene = Scene(**scene_fields(d, p.parent))
    except SceneError as e:
        raise SceneError(f"{e} (in {p})") from None
    return replace(scene, source=p)


def parse_scene(d: Any, base_dir: Path) -> Scene:
    """Validate the scene dict `d`; relative mesh paths resolve against `base_dir`."""
    return Scene(**scene_fields(d, base_dir))


class _JSONObject(dict):
    """A parsed JSON object that remembers the first key it saw twice (`json` keeps the last one silently)."""

    duplicate: str | None = None

    @classmethod
    def from_pairs(cls, pairs) -> _JSONObject:
        d = cls()
        for k, v in pairs:
            if k in d and d.duplicate is None:
                d.duplicate = k
            d[k] = v
        return d

    @staticmethod
    def find_duplicate(v: Any, key: str = "") -> str | None:
        """The key path of the first key given twice in `v` (outer objects first), else None."""
        if isinstance(v, dict):
            if getattr(v, "duplicate", None) is not None:
                return f"{key}.{v.duplicate}" if key else v.duplicate
            items = ((f"{key}.{k}" if key else k, x) for k, x in v.items())
        elif isinstance(v, list):
            items = ((f"{key}[{i}]", x) for i, x in enumerate(v))
        else:
            return None
        for k, x in items:
            found = _JSONObject.find_duplicate(x, k)
            if found is not None:
                return found
        return None
