"""Shared fixtures. Makes `src/` importable when shadelab is not installed."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

_SRC = Path(__file__).resolve().parents[1] / "src"
if importlib.util.find_spec("shadelab") is None and _SRC.is_dir():
    sys.path.insert(0, str(_SRC))

SHARED_MESHES = Path(__file__).resolve().parents[2] / "shared" / "meshes"


@pytest.fixture(scope="session")
def shared_meshes() -> Path:
    """The project's test meshes (../shared/meshes next to the repo); skips when they are absent."""
    if not SHARED_MESHES.is_dir():
        pytest.skip(f"shared test meshes not found at {SHARED_MESHES} (they live next to the repository)")
    return SHARED_MESHES
