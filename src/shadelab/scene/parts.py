"""The parts of a scene (mesh reference, transform, camera, image, lights, material): typed, frozen
dataclasses with SCENE.md's defaults. Their own module, so that the parser builds them without importing the
`Scene` that calls it."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from .values import Vec3


@dataclass(frozen=True)
class MeshRef:
    """Either a mesh file (absolute path) or a built-in primitive with its filled-in params."""

    path: Path | None
    primitive: str | None
    params: dict = field(default_factory=dict, hash=False)


@dataclass(frozen=True)
class Transform:
    scale: Vec3 = (1.0, 1.0, 1.0)
    rotate_deg: Vec3 = (0.0, 0.0, 0.0)
    translate: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Camera:
    eye: Vec3
    target: Vec3
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_y_deg: float = 45.0
    near: float = 0.1
    far: float = 100.0


@dataclass(frozen=True)
class ImageSpec:
    width: int = 512
    height: int = 512
    background: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Light:
    type: str
    position: Vec3 | None
    direction: Vec3 | None
    color: Vec3 = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class Material:
    color: Vec3 = (0.8, 0.8, 0.8)
    ka: float = 0.1
    kd: float = 0.7
    ks: float = 0.3
    shininess: float = 32.0
