"""Accuracy of the span methods against `phong` on the shared test meshes (the table in docs/methods.md).

    python tools/accuracy_table.py [--size 512] [--meshes sphere spot bunny] [--kmax 5] [--out FILE.md]

Each mesh is framed from its bounding box (perspective camera, fov 45°, seen from the front-right and a little
above; one point light up-left of the eye; material colour 0.8/0.35/0.2, ka 0.1, kd 0.7, ks 0.5, shininess 40;
`interpolation: perspective`, local viewer), rendered with `phong` as the reference and with every method, and
compared by `shadelab.metrics.compare`. Prints a markdown table.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from shadelab.metrics import compare  # noqa: E402
from shadelab.paths import meshes_dir  # noqa: E402
from shadelab.renderer import render  # noqa: E402
from shadelab.scene import Scene  # noqa: E402

MESHES = meshes_dir()
FILES = {
    "sphere": "sphere/sphere-cylcoords-1k.obj",
    "spot": "spot/spot_triangulated.obj",
    "bunny": "bunny/bun_zipper.ply",
}
# bounding boxes from ../shared/meshes/README.md
BOXES = {
    "sphere": ((-115.324, -115.324, -115.324), (115.324, 115.324, 115.324)),
    "spot": ((-0.4716, -0.7368, -0.6689), (0.4716, 0.9536, 1.0490)),
    "bunny": ((-0.09469, 0.03299, -0.06187), (0.06101, 0.18732, 0.05880)),
}


def scene_for(name: str, size: int) -> Scene:
    lo, hi = (np.asarray(v, float) for v in BOXES[name])
    c = (lo + hi) / 2
    r = np.linalg.norm(hi - lo) / 2
    d = np.array([0.5, 0.3, 1.0])
    d /= np.linalg.norm(d)
    dist = 1.15 * r / np.sin(np.radians(22.5))
    eye = c + dist * d
    light = eye + r * np.array([-2.0, 3.0, 0.5])
    return Scene.from_dict({
        "version": 1,
        "mesh": {"path": str(MESHES / FILES[name])},
        "camera": {"eye": eye.tolist(), "target": c.tolist(), "fov_y_deg": 45.0,
                   "near": float(dist - 1.5 * r), "far": float(dist + 1.5 * r)},
        "image": {"width": size, "height": size},
        "lights": [{"type": "point", "position": light.tolist()}],
        "material": {"color": [0.8, 0.35, 0.2], "ka": 0.1, "kd": 0.7, "ks": 0.5, "shininess": 40.0},
        "viewer": "local",
        "interpolation": "perspective",
    })


def methods(kmax: int) -> list[str]:
    out = ["phong-scalar", "slerp", "equal-angle"]
    for k in range(1, kmax + 1):
        out += [f"binary:k={k}", f"binary:k={k},tail=exact", f"equal-angle:k={k}"]
    # divisor=shared is the same formula (equal to per-point within float rounding): one row to show it
    return out + ["binary:k=3,divisor=shared", "gouraud"]


def fmt(v, spec):
    return "n/a" if v is None else format(v, spec)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--meshes", nargs="+", default=list(FILES))
    ap.add_argument("--kmax", type=int, default=5)
    ap.add_argument("--out", type=Path)
    a = ap.parse_args(argv)
    lines = [f"Reference: `phong`; {a.size}x{a.size}; command: `python tools/accuracy_table.py --size {a.size} "
             f"--meshes {' '.join(a.meshes)} --kmax {a.kmax}`", "",
             "| mesh | method | angle max° | angle mean° | angle p99° | level max | level mean | PSNR dB | "
             "frac > 1 level | pixels |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    t0 = time.perf_counter()
    for name in a.meshes:
        if not (MESHES / FILES[name]).is_file():
            print(f"skipping {name}: {MESHES / FILES[name]} not found", file=sys.stderr)
            continue
        from shadelab.mesh import load_mesh

        scene = scene_for(name, a.size)
        mesh = load_mesh(scene.mesh, scene.normals)
        ref = render(scene, "phong", mesh=mesh)
        for m in methods(a.kmax):
            r = compare(render(scene, m, mesh=mesh), ref)
            lines.append(f"| {name} | `{m}` | {fmt(r['angle_max_deg'], '.3g')} | {fmt(r['angle_mean_deg'], '.2g')} | "
                         f"{fmt(r['angle_p99_deg'], '.2g')} | {r['level_max']} | {r['level_mean']:.4f} | "
                         f"{r['psnr_db']:.1f} | {r['frac_over_1']:.2e} | {r['pixels']} |")
    text = "\n".join(lines) + "\n"
    print(text)
    print(f"({time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    if a.out:
        a.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
