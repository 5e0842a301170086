"""Scenes made for a mesh: a camera framing its bounding box from a direction, a light fixed to the camera.

The benchmark's mesh scenes, the sweep's views and the turntables all start here, so "the camera framing
the mesh like the examples" means one thing.
"""
from __future__ import annotations

import math

import numpy as np

from .defaults import default_scene_dict

FOV_DEG = 35.0
#: The bounding sphere fills this much of the narrower half-field (in tangent): where the sphere touched
#: the frustum, a box corner on it could still cover a border pixel's centre.
FILL = 0.95


def _narrow_half_angle(width: int, height: int) -> float:
    """Half the narrower of the two fields of view (radians): the vertical FOV_DEG, or the horizontal one
    where the image is taller than wide (tan(h/2) = aspect tan(v/2))."""
    half_y = math.radians(FOV_DEG / 2)
    return min(half_y, math.atan(math.tan(half_y) * width / height))


def framing_distance(radius: float, width: int, height: int) -> float:
    """How far from the centre of a sphere of `radius` the camera must be for the whole sphere to be in a
    width x height image: r / sin(a), a the narrower half-FOV narrowed to FILL of it (in tangent), where the
    view cone touches the sphere. (At 0.9 r / tan(fov/2) it cut the sphere off, and with it the box corners,
    which lie on the bounding sphere.)"""
    return radius / math.sin(math.atan(FILL * math.tan(_narrow_half_angle(width, height))))


def framed_scene_dict(mesh_path, width: int, height: int, bounds, view=(0.0, 0.25, 1.0)) -> dict:
    """A scene that frames the mesh's bounding box seen from direction `view` (from the box centre
    towards the eye; Y up), with a point light up-left of the eye and a local viewer (N, L, V
    interpolated: nvec = 3). `mesh_path` goes into the scene as given (str)."""
    lo, hi = (np.asarray(v, np.float64) for v in bounds)
    c = (lo + hi) / 2
    r = float(np.linalg.norm(hi - lo) / 2) or 1.0
    dist = framing_distance(r, width, height)  # the box's bounding sphere wholly in view
    view = np.asarray(view, np.float64)
    view /= np.linalg.norm(view)
    eye = c + dist * view
    # Y up, unless the view is (nearly) vertical: then -z is up, so the camera is never degenerate
    up = np.array([0.0, 1.0, 0.0]) if abs(view[1]) < 0.999 else np.array([0.0, 0.0, -1.0])
    right = np.cross(up, view)
    right /= np.linalg.norm(right)
    ldir = view - 0.6 * right + 0.7 * up
    light = c + 3.0 * dist * ldir / np.linalg.norm(ldir)
    d = default_scene_dict()
    d.update({
        "mesh": {"path": str(mesh_path)},
        "transform": {"scale": [1.0, 1.0, 1.0], "rotate_deg": [0.0, 0.0, 0.0], "translate": [0.0, 0.0, 0.0]},
        "camera": {"eye": eye.tolist(), "target": c.tolist(), "up": up.tolist(), "fov_y_deg": FOV_DEG,
                   "near": max(dist - 1.5 * r, 1e-3 * dist), "far": dist + 1.5 * r},
        "image": {"width": int(width), "height": int(height), "background": [0.05, 0.05, 0.08]},
        "lights": [{"type": "point", "position": light.tolist(), "color": [1.0, 1.0, 1.0]}],
    })
    return d


def _turn(x_deg: float, y_deg: float, z_deg: float) -> np.ndarray:
    """The rotation Ry(y) Rx(x) Rz(z) (degrees)."""
    a, b, c = (math.radians(v) for v in (x_deg, y_deg, z_deg))
    rx = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    rz = np.array([[math.cos(c), -math.sin(c), 0], [math.sin(c), math.cos(c), 0], [0, 0, 1]])
    return ry @ rx @ rz


#: The turn applied to the Fibonacci lattice. The plain lattice puts a view in the horizontal plane for
#: every odd n (`--views 1` saw a plate lying in a coordinate plane edge-on: 0 pixels). Turned, the lattice
#: of n <= 12 views keeps each direction at least 2.8 degrees out of every coordinate plane (min |component|
#: 0.049, checked in tests/test_sweep.py), and one view is (0.52, 0.58, 0.63): above, right, in front.
LATTICE_TURN = _turn(18.0, -6.0, 51.0)


def sphere_directions(n: int) -> np.ndarray:
    """(n, 3) unit vectors spread evenly over the sphere: a Fibonacci lattice under a fixed turn
    (`LATTICE_TURN`), so that no direction of a small set lies in a coordinate plane, where flat parts
    (plates, trays) would be seen edge-on. Larger sets come closer to those planes, as any even spread must."""
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    i = np.arange(n) + 0.5
    y = 1.0 - 2.0 * i / n
    r = np.sqrt(np.maximum(0.0, 1.0 - y * y))
    phi = i * math.pi * (3.0 - math.sqrt(5.0))
    return np.stack([r * np.sin(phi), y, r * np.cos(phi)], axis=1) @ LATTICE_TURN.T


def orbit_over_pole(eye, target, azimuth_deg: float, elevation_deg: float, up=(0.0, 1.0, 0.0)):
    """(eye, up) of the camera `orbit` moves, except that elevation goes on over the pole instead of
    stopping there: the camera keeps turning on its great circle, and past the pole its up vector is the
    circle's tangent (the picture turns over as the camera does; never parallel to the view). Within the
    poles the result is `orbit`'s eye with `up` unchanged."""
    e = np.asarray(eye, np.float64) - np.asarray(target, np.float64)
    u = np.asarray(up, np.float64)
    u = u / np.linalg.norm(u)
    base_el = math.atan2(float(np.dot(e, u)), float(np.linalg.norm(e - np.dot(e, u) * u)) or 1e-300)
    el = base_el + math.radians(elevation_deg)
    if abs(el) < math.pi / 2 - 1e-4:
        return orbit(eye, target, azimuth_deg, elevation_deg, up), np.asarray(up, np.float64)
    flat = orbit(eye, target, azimuth_deg, -math.degrees(base_el), up)  # on the horizon, turned by azimuth
    t = np.asarray(target, np.float64)
    h = (flat - t) / np.linalg.norm(flat - t)
    dist = float(np.linalg.norm(e))
    return t + dist * (math.cos(el) * h + math.sin(el) * u), -math.sin(el) * h + math.cos(el) * u


def orbit(eye, target, azimuth_deg: float, elevation_deg: float = 0.0, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """`eye` turned about the vertical axis through `target` by azimuth (degrees, counter-clockwise seen
    from above) and raised by elevation (degrees, towards `up`), at the same distance."""
    e = np.asarray(eye, np.float64) - np.asarray(target, np.float64)
    u = np.asarray(up, np.float64)
    u /= np.linalg.norm(u)
    dist = float(np.linalg.norm(e))
    horiz = e - np.dot(e, u) * u
    base_el = math.atan2(float(np.dot(e, u)), float(np.linalg.norm(horiz)) or 1e-300)
    if np.linalg.norm(horiz) < 1e-12 * max(dist, 1e-300):
        horiz = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 0.0, 1.0])
    h = horiz / np.linalg.norm(horiz)
    side = np.cross(u, h)
    az = math.radians(azimuth_deg)
    h2 = math.cos(az) * h + math.sin(az) * side
    el = base_el + math.radians(elevation_deg)
    el = max(-math.pi / 2 + 1e-4, min(math.pi / 2 - 1e-4, el))  # never onto the up axis (degenerate camera)
    return np.asarray(target, np.float64) + dist * (math.cos(el) * h2 + math.sin(el) * u)
