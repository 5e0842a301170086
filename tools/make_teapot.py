"""Regenerate src/shadelab/data/teapot.npz from McGuire's CC0 teapot.obj (see TEAPOT-LICENSE.txt).

Usage: python tools/make_teapot.py [path/to/teapot.obj]   (default: ../shared/meshes/teapot/teapot.obj)

Keeps the file's positions and position indices (UVs dropped), fan-triangulates polygons as
(v0, vi, vi+1), welds identical positions only if the file repeats them, and stores float32
positions + int32 faces. Normals are not stored: the loader computes smooth normals (SCENE.md).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SRC = ROOT.parent / "shared" / "meshes" / "teapot" / "teapot.obj"
OUT = ROOT / "src" / "shadelab" / "data" / "teapot.npz"


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    verts: list[list[float]] = []
    tris: list[tuple[int, int, int]] = []
    for line in path.read_text().splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            verts.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            idx = []
            for tok in parts[1:]:
                i = int(tok.split("/")[0])
                idx.append(i - 1 if i > 0 else len(verts) + i)
            for k in range(1, len(idx) - 1):
                tris.append((idx[0], idx[k], idx[k + 1]))
    return np.asarray(verts, dtype=np.float64), np.asarray(tris, dtype=np.int64)


def main(argv: list[str]) -> None:
    src = Path(argv[1]) if len(argv) > 1 else DEFAULT_SRC
    pos, faces = read_obj(src)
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
