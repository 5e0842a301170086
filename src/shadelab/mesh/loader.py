"""Mesh files -> `Mesh`: OBJ by its own reader, PLY, STL, OFF and glTF/GLB through trimesh.

OBJ is read here (`read_obj`): trimesh 5.2.4's OBJ reader resolves negative indices against
the wrong vertex list when objects interleave vertices and faces (every Cornell-box part comes
out with the last object's vertices), and `force="mesh"` / `load_mesh` drop OBJ normals on some load paths.
PLY, STL, OFF and glTF/GLB go through `trimesh.load(process=False)`, so nothing is merged or reordered.
"""
from __future__ import annotations

import logging
import os
import warnings
from pathlib import Path

import numpy as np

from ..errors import MeshError, MeshWarning
from ..scene.values import FLOAT32_MAX, MESH_EXTENSIONS, NORMALS_MODES
from ..textfile import encoding_message, foreign_encoding, read_text
from .model import Mesh, build_mesh


def read_obj(path: Path) -> tuple[list[tuple], int]:
    """Parse an OBJ into one part: positions, fan-triangulated faces and per-corner file normals.

    Without `vn` references the vertices are the file's `v` lines, in order. With them, a vertex
    is a distinct (v, vn) pair in first-use order (so a cube with 6 face normals has 24 vertices);
    corners without a vn are flagged in the mask and get smooth normals. Negative indices are
    relative to the lines read so far, as the OBJ spec says. UVs, groups and materials are ignored.
    """
    # UTF-8 with or without BOM (a BOM left in place would hide the first line); bytes that are not UTF-8
    # can only be in comments and names, which are ignored
    text = read_text(path, MeshError, "mesh file", strict=False)
    pos: list[list[float]] = []
    pos_lines: list[int] = []  # the line number of each `v` line, to name a bad vertex as the file counts it
    nrm: list[list[float]] = []
    corners: list[tuple[int, int]] = []  # (v index, vn index or -1) per triangle corner
    group, groups_used = "", set()  # `o`/`g` names that have faces: reported as stats["parts"]
    short_faces: list[int] = []  # line numbers of face lines with fewer than 3 vertices (skipped)
    normal_refs_ignored = 0  # face corners naming a normal in a file without `vn` lines (trimesh's reading)
    lines = text.replace("\\\r\n", " ").replace("\\\n", " ").splitlines()
    for lineno, line in enumerate(lines, 1):
        parts = line.split()
        if not parts:
            continue
        tag = parts[0]
        try:
            if tag == "v":
                pos.append([float(x) for x in parts[1:4]])
                pos_lines.append(lineno)
                if len(parts) < 4:
                    raise ValueError("a vertex needs 3 coordinates")
            elif tag == "vn":
                nrm.append([float(x) for x in parts[1:4]])
                if len(parts) < 4:
                    raise ValueError("a normal needs 3 components")
            elif tag in ("o", "g"):
                group = f"{tag} {' '.join(parts[1:])}"
            elif tag == "f":
                poly = []
                for tok in parts[1:]:
                    fields = tok.split("/")
                    vi = _obj_index(fields[0], len(pos), "vertex")
                    ni = -1
                    if len(fields) > 2 and fields[2]:
                        if nrm:
                            ni = _obj_index(fields[2], len(nrm), "normal")
                        else:
                            int(fields[2])  # still a number, or the line is broken
                            normal_refs_ignored += 1
                    poly.append((vi, ni))
                if len(poly) < 3:
                    short_faces.append(lineno)
                    continue
                for k in range(1, len(poly) - 1):
                    corners += (poly[0], poly[k], poly[k + 1])
                groups_used.add(group)
        except ValueError as e:
            raise MeshError(f"{path}: line {lineno}: {e}") from None
    if normal_refs_ignored:
        warnings.warn(MeshWarning(f"{path}: the faces name normals (f v//vn) but the file has no `vn` lines: "
                                  f"the normal indices were ignored ({normal_refs_ignored} corners)"), stacklevel=4)
    if short_faces:
        n = len(short_faces)
        warnings.warn(MeshWarning(f"{path}: skipped {n} face line{'s' if n > 1 else ''} with fewer than 3 "
                                  f"vertices (line {', '.join(map(str, short_faces[:5]))}"
                                  f"{', ...' if n > 5 else ''})"), stacklevel=4)
    if not corners:
        return [], 0
    nparts = len(groups_used)
    positions = np.asarray(pos, dtype=np.float64)
    _check_obj_positions(path, positions, pos_lines)
    c = np.asarray(corners, dtype=np.int64)
    if not np.any(c[:, 1] >= 0):
        return [(positions, c[:, 0].reshape(-1, 3), None, None)], nparts
    key = c[:, 0] * (len(nrm) + 1) + (c[:, 1] + 1)
    uniq, first, inv = np.unique(key, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")  # vertices in first-use order
    rank = np.empty(len(uniq), dtype=np.int64)
    rank[order] = np.arange(len(uniq))
    vert = c[first[order]]
    normals_arr = np.full((len(vert), 3), np.nan)
    has = vert[:, 1] >= 0
    if nrm:
        normals_arr[has] = np.asarray(nrm, dtype=np.float64)[vert[has, 1]]
    return [(positions[vert[:, 0]], rank[inv.reshape(-1)].reshape(-1, 3), normals_arr, has)], nparts


def _check_obj_positions(path: Path, positions: np.ndarray, lines: list[int]) -> None:
    """MeshError for NaN, infinite or beyond-float32 positions, naming the first as the file counts it: vertex
    k (OBJ numbers its `v` lines from 1) on line n (`build_mesh` would name a row of the reindexed array)."""
    for bad, what in ((~np.isfinite(positions).all(axis=1), "are NaN or infinite"),
                      ((np.abs(positions) > FLOAT32_MAX).any(axis=1),
                       "are beyond float32 range (magnitude <= 3.4e38: the renderer computes in float32)")):
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise MeshError(f"{path}: {int(bad.sum())} vertex position(s) {what} "
                            f"(first: vertex {i + 1}, line {lines[i]}: {positions[i].tolist()})")


def _obj_index(field_text: str, count: int, what: str) -> int:
    i = int(field_text)
    j = i - 1 if i > 0 else count + i
    if i == 0 or not 0 <= j < count:
        raise ValueError(f"{what} index {i} is out of range (1..{count} or -{count}..-1 here)")
    return j


def _read_parts(path: Path) -> tuple[list[tuple], int]:
    """Parts and the part count; a part is (positions, faces, file normals or None, has-file-normal mask or None) per triangle-mesh part,
    scene-graph node transforms applied (normals by the inverse transpose)."""
    if path.suffix.lower() == ".obj":
        return read_obj(path)
    if path.suffix.lower() == ".ply":
        check_ascii_ply_length(path)
    import trimesh

    log = logging.getLogger("trimesh")
    level = log.level
    log.setLevel(logging.ERROR)  # its warnings (missing textures etc.) are not the user's problem here
    try:
        loaded = trimesh.load(str(path), process=False)
    except Exception as e:  # trimesh raises anything from ValueError to struct.error on bad files
        with open(path, "rb") as f:
            enc = foreign_encoding(f.read(4))
        if enc is not None:  # trimesh reads UTF-16 OFF and STL, not PLY: say why it failed
            raise MeshError(f"{path}: cannot read mesh file: {encoding_message(enc)}") from None
        raise MeshError(f"{path}: cannot read mesh file: {type(e).__name__}: {e}".splitlines()[0]) from None
    finally:
        log.setLevel(level)
    if isinstance(loaded, trimesh.Scene):
        items = []
        for node in loaded.graph.nodes_geometry:
            transform, geom_name = loaded.graph[node]
            items.append((loaded.geometry[geom_name], np.asarray(transform, dtype=np.float64)))
    else:
        items = [(loaded, None)]
    parts = []
    points = 0
    for geom, transform in items:
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            points += len(getattr(geom, "vertices", ()))
            continue  # point clouds and paths have no triangles to draw
        has_normals = "vertex_normals" in geom._cache  # file normals only: trimesh computes them lazily
        pos = np.array(geom.vertices, dtype=np.float64)
        faces = np.array(geom.faces, dtype=np.int64)
        nrm = np.array(geom._cache["vertex_normals"], dtype=np.float64) if has_normals else None
        if nrm is not None and nrm.shape != pos.shape:
            nrm = None
        if transform is not None and not np.array_equal(transform, np.eye(4)):
            pos = pos @ transform[:3, :3].T + transform[:3, 3]
            if nrm is not None:
                try:
                    nmat = np.linalg.inv(transform[:3, :3]).T
                except np.linalg.LinAlgError:
                    raise MeshError(f"{path}: a scene node has a singular transform") from None
                nrm = nrm @ nmat.T
        parts.append((pos, faces, nrm, None))
    if not parts and points:
        raise MeshError(f"{path}: the file holds {points} points and no faces (a point cloud: nothing to shade)")
    return parts, len(parts)


def check_ascii_ply_length(path: Path) -> None:
    """An ASCII PLY whose body is shorter than its header declares is refused, naming what was declared and
    what was found (trimesh reads what is there without a word; its binary reader already refuses).
    ASCII PLY holds one element per line (the format's rule), so lines are counted per element in order."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        return  # not a PLY header trimesh can read either: its error names the problem
    header = data[:end].decode("ascii", "replace").splitlines()
    if not any(ln.split()[:2] == ["format", "ascii"] for ln in header):
        return
    elements = []
    for ln in header:
        w = ln.split()
        if len(w) >= 3 and w[0] == "element":
            try:
                elements.append((w[1], int(w[2])))
            except ValueError:
                return
    nl = data.find(b"\n", end)
    lines = 0 if nl < 0 else sum(1 for ln in data[nl + 1:].splitlines() if ln.strip())
    def n_of(n: int, name: str) -> str:
        return f"{n} " + ({"vertex": "vertices", "face": "faces"}.get(name, f"{name} elements") if n != 1 else name)

    found, left = [], lines
    for name, count in elements:
        found.append(min(left, count))
        left -= found[-1]
    if found != [c for _, c in elements]:
        raise MeshError(f"{path}: the file ends early: its header declares "
                        f"{' and '.join(n_of(c, n) for n, c in elements)}, the file holds "
                        f"{' and '.join(n_of(k, n) for (n, _), k in zip(elements, found))}")


def load_mesh_file(path: str | Path, normals: str = "auto") -> Mesh:
    """Read OBJ, PLY, STL, OFF or glTF/GLB; multi-part files are concatenated. See `Mesh` for stats."""
    if normals not in NORMALS_MODES:
        raise MeshError(f"normals: must be one of {', '.join(NORMALS_MODES)}, got {normals!r}")
    if not isinstance(path, (str, os.PathLike)):
        raise MeshError(f"path: must be a str or os.PathLike naming a mesh file, got {type(path).__name__}")
    path = Path(path).expanduser().resolve()
    if path.is_dir():
        raise MeshError(f"{path}: is a directory, not a mesh file ({', '.join(MESH_EXTENSIONS)})")
    if path.suffix.lower() not in MESH_EXTENSIONS:
        raise MeshError(f"{path}: unknown mesh extension {path.suffix!r} (supported: {', '.join(MESH_EXTENSIONS)})")
    if not path.exists():
        raise MeshError(f"{path}: mesh file not found")
    if not path.is_file():
        raise MeshError(f"{path}: not a regular file")
    parts, nparts = _read_parts(path)
    if not parts:
        raise MeshError(f"{path}: the file has no triangles (zero faces)")
    offsets = np.cumsum([0] + [len(p[0]) for p in parts])
    positions = np.concatenate([p[0] for p in parts])
    faces = np.concatenate([p[1] + o for p, o in zip(parts, offsets)])
    file_normals = mask = None
    if any(p[2] is not None for p in parts):
        file_normals = np.concatenate([p[2] if p[2] is not None else np.full_like(p[0], np.nan) for p in parts])
        mask = np.concatenate([np.full(len(p[0]), p[2] is not None) if p[3] is None else p[3] for p in parts])
    return build_mesh(positions, faces, path.name, normals, file_normals=file_normals,
                      file_normal_mask=mask, parts=nparts, source=str(path))


