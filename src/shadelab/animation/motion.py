"""Turntable motions: the scene of each frame of an animation, made from one scene and an angle.

- `camera`: the camera (eye and target) turns about the vertical axis (the camera's up) through the centre of
  the mesh's bounding box, so that centre stays where frame 0 shows it even when `camera.target` is off it
  (the mesh and the lights stay put);
- `object`: the mesh turns about its up axis (`transform.rotate_deg[1]` grows; camera and lights stay);
- `light`:  every light circles the line of sight (the axis from the target to the eye), keeping its angle
  to it, so the lit side stays in view while the highlight travels; camera and mesh stay, so every pixel
  shows the same surface point in every frame (what the temporal error needs).

A whole turn (degrees a multiple of 360) steps by degrees / frames, so the loop closes without a repeated
frame; any other arc steps by degrees / (frames - 1), so the last frame shows the arc's end.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import ShadelabError
from ..scene.values import integer, number

MOTIONS = ("camera", "object", "light")
#: Bounds of the animation's parameters (checked by `check_params`).
MAX_FRAMES = 10000
MAX_DEGREES = 3600.0
MAX_FPS = 240.0


def check_params(frames, degrees, fps=24.0, motion: str = "light", *, keys=("frames", "degrees", "fps", "motion")):
    """(frames, degrees, fps, motion) checked: frames an integer in 2..MAX_FRAMES, degrees finite, non-zero
    and at most MAX_DEGREES either way, fps in (0, MAX_FPS], motion one of MOTIONS. `keys` name them in
    the one-line error (the CLI passes its option names)."""
    kf, kd, kr, km = keys
    frames = integer(frames, kf, min_value=2, max_value=MAX_FRAMES)
    degrees = number(degrees, kd)
    if degrees == 0 or abs(degrees) > MAX_DEGREES:
        raise ShadelabError(f"{kd}: must be non-zero and within ±{MAX_DEGREES:g}, got {degrees:g}")
    fps = number(fps, kr, gt=0.0)
    if fps > MAX_FPS:
        raise ShadelabError(f"{kr}: must be at most {MAX_FPS:g}, got {fps:g}")
    if motion not in MOTIONS:
        raise ShadelabError(f"{km}: must be one of {', '.join(MOTIONS)}, got {motion!r}")
    return frames, degrees, fps, motion


def frame_angles(frames: int, degrees: float) -> np.ndarray:
    """The angle (degrees) of each frame: see the module doc for the step."""
    whole_turn = math.isclose(degrees / 360.0, round(degrees / 360.0), abs_tol=1e-9)
    step = degrees / frames if whole_turn else degrees / (frames - 1)
    return np.arange(frames) * step


def orbit_centre(scene, mesh) -> np.ndarray:
    """The centre of `mesh`'s bounding box in world space (the scene's transform applied to its corners):
    what a camera motion turns about."""
    from ..camera import model_matrix

    lo, hi = mesh.bounds()
    corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    t = scene.transform
    world = (model_matrix(t.scale, t.rotate_deg, t.translate) @ corners.T).T[:, :3]
    return (world.min(axis=0) + world.max(axis=0)) / 2


def scene_at(scene, motion: str, angle_deg: float, centre=None):
    """`scene` with `motion` turned by `angle_deg` (a validated Scene of the same mesh). A camera motion
    turns eye and target about the up axis through `centre` (`orbit_centre`; default: camera.target)."""
    cam = scene.camera
    if motion == "camera":
        c = np.asarray(cam.target if centre is None else centre, np.float64)
        rot = rotation(np.asarray(cam.up, np.float64), angle_deg)
        return scene.with_camera(eye=c + rot @ (np.asarray(cam.eye, np.float64) - c),
                                 target=c + rot @ (np.asarray(cam.target, np.float64) - c))
    if motion == "object":
        rx, ry, rz = scene.transform.rotate_deg
        return scene.with_transform(rotate_deg=[rx, ry + angle_deg, rz])
    if motion == "light":
        target = np.asarray(cam.target, np.float64)
        rot = rotation(np.asarray(cam.eye, np.float64) - target, angle_deg)
        lights = []
        for li in scene.to_dict()["lights"]:
            if "position" in li:
                li["position"] = target + rot @ (np.asarray(li["position"], np.float64) - target)
            else:
                li["direction"] = rot @ np.asarray(li["direction"], np.float64)
            lights.append(li)
        return scene.with_lights(lights)
    raise ShadelabError(f"motion: must be one of {', '.join(MOTIONS)}, got {motion!r}")


def rotation(axis: np.ndarray, angle_deg: float) -> np.ndarray:
    """(3, 3) rotation by `angle_deg` about `axis` (right-handed: counter-clockwise seen from its tip)."""
    k = np.asarray(axis, np.float64)
    k = k / np.linalg.norm(k)
    a = math.radians(angle_deg)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(a) * kx + (1.0 - math.cos(a)) * (kx @ kx)
