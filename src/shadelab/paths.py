"""Where shadelab finds the test meshes: one rule for the tests, examples, benchmarks, sweeps and tools.

`SHADELAB_MESHES` names the folder when it is set; otherwise it is `shared/meshes` beside the checkout the
package was imported from (the project's layout: `<work>/main/src/shadelab` and `<work>/shared/meshes`).
Scene files may write `${SHADELAB_MESHES}/spot/spot_triangulated.obj`: the scene parser expands it the same
way, so the shipped examples follow the variable.
"""
from __future__ import annotations

import os
from pathlib import Path

MESHES_ENV = "SHADELAB_MESHES"


def default_meshes_dir() -> Path:
    """`shared/meshes` beside the repository this package lives in."""
    return (Path(__file__).resolve().parents[3] / "shared" / "meshes").resolve()


def meshes_dir() -> Path:
    """The test-mesh folder: $SHADELAB_MESHES, else `default_meshes_dir()` (it may not exist)."""
    env = os.environ.get(MESHES_ENV, "").strip()
    return Path(env).expanduser().resolve() if env else default_meshes_dir()


def expand_mesh_path(text: str) -> str:
    """`${SHADELAB_MESHES}` / `$SHADELAB_MESHES` in a mesh path replaced by `meshes_dir()`."""
    for token in ("${" + MESHES_ENV + "}", "$" + MESHES_ENV):
        if token in text:
            text = text.replace(token, str(meshes_dir()))
    return text
