"""Regenerate src/shadelab/data/teapot.npz from McGuire's CC0 teapot.obj (see TEAPOT-LICENSE.txt).

Usage: python tools/make_teapot.py [path/to/teapot.obj]   (default: $SHADELAB_MESHES/teapot/teapot.obj)

Keeps the file's positions and position indices (UVs dropped), fan-triangulates polygons as
(v0, vi, vi+1), welds identical positions only if the file repeats them, and stores float32
positions + int32 faces. Normals are not stored: the loader computes smooth normals (SCENE.md).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
OUT = ROOT / "src" / "shadelab" / "data" / "teapot.npz"

from shadelab.mesh.loader import read_obj  # noqa: E402  (the package's own OBJ reader)
from shadelab.paths import meshes_dir  # noqa: E402


def main(argv: list[str]) -> None:
    src = Path(argv[1]) if len(argv) > 1 else meshes_dir() / "teapot" / "teapot.obj"
    parts, _ = read_obj(src)
    pos, faces = parts[0][0], parts[0][1]
    pos32 = (pos + 0.0).astype(np.float32)  # + 0.0 turns -0.0 into 0.0 so equal positions compare equal
    uniq, inv = np.unique(pos32, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    if len(uniq) < len(pos32):  # the file repeats positions: weld them
        print(f"welding {len(pos32) - len(uniq)} repeated positions")
        # keep first-occurrence order
        first = np.full(len(uniq), len(pos32))
        np.minimum.at(first, inv, np.arange(len(pos32)))
        order = np.argsort(first)
        remap = np.empty(len(uniq), dtype=np.int64)
        remap[order] = np.arange(len(uniq))
        pos32, faces = uniq[order], remap[inv][faces]
    OUT.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(OUT, positions=pos32, faces=faces.astype(np.int32))
    print(f"{src} -> {OUT}: {len(pos32)} positions, {len(faces)} triangles, {OUT.stat().st_size} bytes")


if __name__ == "__main__":
    main(sys.argv)
