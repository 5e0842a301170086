"""Mesh loading (all formats, quirks of the shared test meshes), normals rules and primitives."""
from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
import trimesh

from shadelab.errors import MeshError
from shadelab.mesh import Mesh, bounds, load_mesh, load_mesh_file, make_primitive
from shadelab.mesh.normals import smooth_normals
from shadelab.scene import MeshRef

# face counts, vertex counts and bounding boxes from ../shared/meshes/README.md
SHARED = [
    ("spot/spot_triangulated.obj", 5856, 2930, (-0.4716, -0.7368, -0.6689), (0.4716, 0.9536, 1.0490)),
    ("bunny/bun_zipper.ply", 69451, 35947, (-0.09469, 0.03299, -0.06187), (0.06101, 0.18732, 0.05880)),
    ("teapot/teapot.obj", 15704, 7850, (-71.89, 0.00, -47.93), (82.29, 79.01, 47.93)),
    ("sphere/sphere-cylcoords-1k.obj", 960, 482, (-115.324,) * 3, (115.324,) * 3),
    ("cube/cube.obj", 12, 24, (-0.5,) * 3, (0.5,) * 3),
    ("cornell-box/CornellBox-Original.obj", 36, 72, (-1.02, 0.00, -1.04), (1.00, 1.99, 0.99)),
    ("armadillo/Armadillo.ply", 345944, 172974, (-63.50, -54.24, -57.71), (63.50, 97.08, 57.71)),
    ("conference/conference.ply", 331179, 194399, (-1020.13, -2.79, -1055.66), (1685.81, 650.29, 668.49)),
]

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"


def _unit(n: np.ndarray) -> bool:
    return bool(np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12))


def _closed(m: Mesh) -> bool:
    t = trimesh.Trimesh(m.positions, m.faces, process=False)
    t.merge_vertices(merge_tex=True, merge_norm=True)
    return bool(t.is_watertight and t.is_winding_consistent and t.volume > 0)


def _assert_one_outward_normal_per_position(m: Mesh, n_positions: int) -> None:
    _, inv = np.unique(m.positions, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    assert inv.max() + 1 == n_positions
    for g in range(n_positions):
        assert (m.normals[inv == g] == m.normals[inv == g][0]).all()
    assert (np.einsum("ij,ij->i", m.normals, m.positions) > 0.5).all()


def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


# --------------------------------------------------------------------------- shared meshes


@pytest.mark.parametrize("rel,faces,verts,lo,hi", SHARED, ids=[s[0].split("/")[0] for s in SHARED])
def test_shared_mesh_loads(shared_meshes, rel, faces, verts, lo, hi):
    m = load_mesh_file(shared_meshes / rel)
    assert m.stats["faces_in"] == faces
    assert len(m.faces) == faces - m.stats["degenerate_skipped"]
    assert m.stats["degenerate_skipped"] == 0  # none of them has an exactly zero-area face
    assert len(m.positions) == verts  # process=False: nothing merged or dropped
    assert m.positions.dtype == np.float64 and m.normals.dtype == np.float64 and m.faces.dtype == np.int32
    assert m.faces.shape[1] == 3 and m.normals.shape == m.positions.shape
    assert _unit(m.normals)
    b_lo, b_hi = m.bounds()
    tol = 0.006 * float(np.max(np.subtract(hi, lo)))
    assert np.allclose(b_lo, lo, atol=tol) and np.allclose(b_hi, hi, atol=tol)
    assert m.name == Path(rel).name


def test_cube_keeps_face_normals(shared_meshes):
    m = load_mesh_file(shared_meshes / "cube" / "cube.obj")
    assert len(m.positions) == 24 and m.stats["normals_source"] == "file"
    assert len(np.unique(m.normals, axis=0)) == 6
    # faceted: every face's 3 corners carry that face's geometric normal
    p = m.positions[m.faces]
    fn = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    fn /= np.linalg.norm(fn, axis=1, keepdims=True)
    for k in range(3):
        assert np.allclose(m.normals[m.faces[:, k]], fn)
    # "smooth" welds by position: one outward normal per corner position (area weights, so not
    # the diagonal: a corner touches 1 or 2 triangles of each face)
    s = load_mesh_file(shared_meshes / "cube" / "cube.obj", normals="smooth")
    assert s.stats["normals_source"] == "smooth"
    _assert_one_outward_normal_per_position(s, 8)


def test_sphere_file_normals_normalized(shared_meshes):
    path = shared_meshes / "sphere" / "sphere-cylcoords-1k.obj"
    raw = np.array([[float(x) for x in line.split()[1:4]] for line in path.read_text().splitlines()
                    if line.startswith("vn ")])
    assert np.abs(np.linalg.norm(raw, axis=1) - 1).max() > 1e-4  # the file's are not unit...
    m = load_mesh_file(path)
    assert m.stats["normals_source"] == "file" and m.stats["normals_recomputed"] == 0
    assert _unit(m.normals)  # ...ours are
    radial = m.positions / np.linalg.norm(m.positions, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", m.normals, radial).min() > 0.999  # and they are the file's radial ones


def test_spot_smooth_across_uv_seams(shared_meshes):
    m = load_mesh_file(shared_meshes / "spot" / "spot_triangulated.obj")
    assert m.stats["normals_source"] == "smooth"
    # corners at exactly the same position carry exactly the same normal
    _, inv, counts = np.unique(m.positions, axis=0, return_inverse=True, return_counts=True)
    inv = inv.reshape(-1)
    for g in np.flatnonzero(counts > 1)[:200]:
        idx = np.flatnonzero(inv == g)
        assert (m.normals[idx] == m.normals[idx[0]]).all()
    # the same also holds for trimesh's UV-split vertex list (3,225 vertices)
    t = trimesh.load(shared_meshes / "spot" / "spot_triangulated.obj", process=False)
    assert len(t.vertices) == 3225
    n, fallback, _ = smooth_normals(np.asarray(t.vertices, float), np.asarray(t.faces))
    _, inv = np.unique(t.vertices, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    seam = np.flatnonzero(np.bincount(inv)[inv] > 1)
    assert len(seam) > 100 and fallback == 0
    first = {}
    for i in seam:
        first.setdefault(inv[i], i)
        assert (n[i] == n[first[inv[i]]]).all()


def test_cornell_box_negative_indices(shared_meshes):
    """trimesh's OBJ reader gets this file wrong (all parts the same quad); ours must not."""
    m = load_mesh_file(shared_meshes / "cornell-box" / "CornellBox-Original.obj")
    assert m.stats["unreferenced"] == 8 and m.stats["parts"] >= 2
    tris = m.positions[m.faces]
    floor = np.all(tris[:, :, 1] == 0.0, axis=1)
    ceiling = np.all(tris[:, :, 1] == 1.99, axis=1)
    light = np.all(tris[:, :, 1] == 1.98, axis=1)
    assert floor.sum() == 2 and ceiling.sum() == 2 and light.sum() == 2
    areas = np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1) / 2
    assert areas.sum() > 20  # 5 walls of ~4 units each, plus the boxes


def test_bunny_unreferenced_ignored_by_bounds(shared_meshes):
    m = load_mesh_file(shared_meshes / "bunny" / "bun_zipper.ply")
    assert m.stats["unreferenced"] == 1113
    lo, hi = bounds(m)
    used = m.positions[np.unique(m.faces)]
    assert (lo == used.min(0)).all() and (hi == used.max(0)).all()


# --------------------------------------------------------------------------- normals modes


def test_flat_mode_splits_every_face(shared_meshes):
    m = load_mesh_file(shared_meshes / "sphere" / "sphere-cylcoords-1k.obj", normals="flat")
    assert m.positions.shape == (3 * 960, 3) and m.stats["normals_source"] == "flat"
    assert (m.faces.reshape(-1) == np.arange(3 * 960)).all()
    n = m.normals.reshape(-1, 3, 3)
    assert (n[:, 0] == n[:, 1]).all() and (n[:, 0] == n[:, 2]).all() and _unit(m.normals)


def test_smooth_is_area_weighted(tmp_path):
    # two faces meet at the origin: a big one in the xy plane (normal +z, cross = 16) and a
    # small one in the xz plane (normal +y, cross = 1); the shared vertex's normal is their sum
    p = _write(tmp_path, "w.obj", "v 0 0 0\nv 4 0 0\nv 0 4 0\nv 0 0 1\nv 1 0 0\nf 1 2 3\nf 1 4 5\n")
    m = load_mesh_file(p)
    n0 = m.normals[0]
    expected = np.array([0, 1.0, 16.0])
    assert np.allclose(n0, expected / np.linalg.norm(expected))


def test_smooth_groups_negative_zero_with_zero(tmp_path):
    # vertex 4 is vertex 1 written as -0: the same position, so both get the summed normal
    p = _write(tmp_path, "z.obj", TRI + "v -0.0 0 -0.0\nv 0 0 1\nf 1 2 3\nf 4 5 2\n")
    m = load_mesh_file(p)
    assert (m.normals[0] == m.normals[3]).all()
    assert np.allclose(m.normals[0], np.array([0, 1.0, 1.0]) / np.sqrt(2))


def test_smooth_fallback_for_cancelling_faces(tmp_path):
    # the same triangle twice with opposite windings: the sum is zero, the largest face wins
    p = _write(tmp_path, "two.obj", TRI + "f 1 2 3\nf 1 3 2\n")
    m = load_mesh_file(p)
    assert m.stats["smooth_fallback"] == 3 and _unit(m.normals)
    assert np.allclose(np.abs(m.normals[:, 2]), 1.0)


def test_zero_length_obj_normal_recomputed(tmp_path):
    p = _write(tmp_path, "zn.obj", TRI + "vn 0 0 0\nvn 0 0 2\nf 1//1 2//2 3//2\n")
    m = load_mesh_file(p)
    assert m.stats["normals_recomputed"] == 1 and m.stats["normals_source"] == "file"
    assert np.allclose(m.normals, [0, 0, 1])


def test_obj_mixed_normals(tmp_path):
    p = _write(tmp_path, "mix.obj", TRI + "v 0 0 1\nv 1 0 1\nv 0 1 1\nvn 1 0 0\n"
               "f 1//1 2//1 3//1\nf 4 5 6\n")
    m = load_mesh_file(p)
    assert m.stats["normals_source"] == "mixed" and m.stats["normals_recomputed"] == 0
    assert np.allclose(m.normals[:3], [1, 0, 0]) and np.allclose(m.normals[3:], [0, 0, 1])


def test_multipart_obj_concatenated(tmp_path):
    p = _write(tmp_path, "parts.obj", "o a\n" + TRI + "f 1 2 3\no b\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf -3 -2 -1\n")
    m = load_mesh_file(p)
    assert len(m.faces) == 2 and m.stats["parts"] == 2
    assert sorted(m.positions[m.faces][:, 0, 2]) == [0.0, 1.0]


def test_quads_fan_triangulated(tmp_path):
    p = _write(tmp_path, "q.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1 4/1\n")
    m = load_mesh_file(p)
    assert m.faces.tolist() == [[0, 1, 2], [0, 2, 3]]


# --------------------------------------------------------------------------- formats


def _ply_bytes(fmt: str, with_normals: bool, last_vertex=(0, 0, 1)) -> bytes:
    verts = [(0, 0, 0), (1, 0, 0), (0, 1, 0), tuple(last_vertex)]
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]  # a closed, outward tetrahedron
    normals = [(-1, -1, -1), (1, -0.2, -0.2), (-0.2, 1, -0.2), (-0.2, -0.2, 1)]
    props = "property float x\nproperty float y\nproperty float z\n"
    if with_normals:
        props += "property float nx\nproperty float ny\nproperty float nz\n"
    head = (f"ply\nformat {fmt} 1.0\nelement vertex 4\n{props}element face 4\n"
            "property list uchar int vertex_indices\nend_header\n").encode()
    rows = [v + (normals[i] if with_normals else ()) for i, v in enumerate(verts)]
    if fmt == "ascii":
        body = "".join(" ".join(map(str, r)) + "\n" for r in rows)
        body += "".join("3 " + " ".join(map(str, f)) + "\n" for f in faces)
        return head + body.encode()
    e = ">" if fmt == "binary_big_endian" else "<"
    body = b"".join(struct.pack(f"{e}{len(r)}f", *r) for r in rows)
    body += b"".join(struct.pack(f"{e}B3i", 3, *f) for f in faces)
    return head + body


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
@pytest.mark.parametrize("with_normals", [False, True])
def test_ply_formats(tmp_path, fmt, with_normals):
    p = tmp_path / "tet.ply"
    p.write_bytes(_ply_bytes(fmt, with_normals))
    m = load_mesh_file(p)
    assert len(m.positions) == 4 and len(m.faces) == 4 and _closed(m)
    assert np.allclose(m.positions[3], [0, 0, 1])
    if with_normals:
        assert m.stats["normals_source"] == "file"
        assert np.allclose(m.normals[0], -np.ones(3) / np.sqrt(3), atol=1e-6)
    else:
        assert m.stats["normals_source"] == "smooth"
    assert _unit(m.normals)


def test_stl_comes_out_smooth(tmp_path):
    p = tmp_path / "box.stl"
    trimesh.creation.box().export(p)
    m = load_mesh_file(p)
    assert len(m.positions) == 36 and len(m.faces) == 12  # STL repeats every corner
    assert m.stats["normals_source"] == "smooth"
    _assert_one_outward_normal_per_position(m, 8)  # welded by position


def test_off(tmp_path):
    p = tmp_path / "box.off"
    trimesh.creation.box().export(p)
    m = load_mesh_file(p)
    assert len(m.positions) == 8 and len(m.faces) == 12 and _closed(m)


def test_glb_with_two_nodes(tmp_path):
    box = trimesh.creation.box()
    box.vertex_normals  # noqa: B018  (computed, so the exporter writes a NORMAL attribute)
    scene = trimesh.Scene()
    scene.add_geometry(box, node_name="left", transform=trimesh.transformations.translation_matrix([-2, 0, 0]))
    rot = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 0, 1])
    rot[:3, 3] = [2, 0, 0]
    scene.add_geometry(box, node_name="right", transform=rot)
    p = tmp_path / "two.glb"
    scene.export(p)
    m = load_mesh_file(p)
    assert m.stats["parts"] == 2 and len(m.faces) == 24 and m.stats["normals_source"] == "file"
    lo, hi = m.bounds()
    assert np.allclose(lo, [-2.5, -0.5, -0.5]) and np.allclose(hi, [2.5, 0.5, 0.5])
    # the normals were carried through the node transforms: still pointing away from each box's centre
    centre = np.where(m.positions[:, :1] < 0, [[-2, 0, 0]], [[2, 0, 0]])
    assert (np.einsum("ij,ij->i", m.normals, m.positions - centre) > 0).all() and _unit(m.normals)


def test_glb_without_normals_is_smooth(tmp_path):
    p = tmp_path / "box.glb"
    trimesh.creation.box().export(p)
    m = load_mesh_file(p)
    assert m.stats["normals_source"] == "smooth" and len(m.faces) == 12


# --------------------------------------------------------------------------- bad input


def test_missing_file(tmp_path):
    p = tmp_path / "nope.obj"
    with pytest.raises(MeshError, match=r"nope\.obj: mesh file not found"):
        load_mesh_file(p)


def test_unknown_extension(tmp_path):
    p = _write(tmp_path, "mesh.xyz", TRI)
    with pytest.raises(MeshError, match=r"mesh\.xyz: unknown mesh extension '\.xyz'"):
        load_mesh_file(p)


@pytest.mark.parametrize("name,content,needle", [
    ("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "NaN or infinite"),
    ("inf.obj", "v 0 0 0\nv 1 inf 0\nv 0 1 0\nf 1 2 3\n", "NaN or infinite"),
    ("empty.obj", TRI, "zero faces"),
    ("flat.obj", TRI + "v 2 0 0\nf 1 2 4\nf 1 1 2\n", "all 2 faces are degenerate"),
    ("range.obj", TRI + "f 1 2 9\n", "line 4: vertex index 9 is out of range"),
    ("word.obj", "v 0 zero 0\n", "line 1"),
    ("junk.ply", "this is not a ply file\n", "cannot read mesh file"),
    ("junk.glb", "garbage", "cannot read mesh file"),
    ("junk.stl", "solid x\nfacet normal 0 0 1\n  outer loop\n vertex 0 0\n", "junk.stl"),
])
def test_bad_files_raise_mesh_error_naming_file(tmp_path, name, content, needle):
    p = _write(tmp_path, name, content)
    with pytest.raises(MeshError) as ei:
        load_mesh_file(p)
    msg = str(ei.value)
    assert msg.startswith(str(p.resolve())) and needle in msg and "\n" not in msg, msg


@pytest.mark.parametrize("content, needle", [
    # the third `v` line, after a comment and a normal: OBJ counts vertices from 1, and the line is named
    ("# a cube corner\nv 0 0 0\nvn 0 0 1\nv 1 0 0\nv nan 1 0\nv 0 1 0\nf 1//1 2//1 4//1\nf 2//1 3//1 4//1\n",
     "(first: vertex 3, line 5:"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1e39\nf 1 2 3\nf 2 3 4\n", "(first: vertex 4, line 4:"),
])
def test_obj_bad_vertex_is_named_as_the_file_counts_it(tmp_path, content, needle):
    p = _write(tmp_path, "bad.obj", content)
    with pytest.raises(MeshError) as ei:
        load_mesh_file(p)
    assert needle in str(ei.value), str(ei.value)


def test_nan_in_binary_ply(tmp_path):
    p = tmp_path / "nan.ply"
    p.write_bytes(_ply_bytes("binary_little_endian", False, last_vertex=(0, np.nan, 1)))
    with pytest.raises(MeshError, match=r"nan\.ply: 1 vertex position.*vertex 3"):
        load_mesh_file(p)


def test_some_degenerate_counted(tmp_path):
    # face 2 repeats an index, face 3 has three collinear corners, face 1 is fine
    p = _write(tmp_path, "d.obj", TRI + "v 2 0 0\nf 1 2 3\nf 1 1 3\nf 1 2 4\n")
    m = load_mesh_file(p)
    assert m.stats["faces_in"] == 3 and m.stats["degenerate_skipped"] == 2 and m.faces.tolist() == [[0, 1, 2]]
    assert m.stats["unreferenced"] == 1 and _unit(m.normals)


def test_bad_normals_mode(tmp_path):
    with pytest.raises(ValueError):
        load_mesh_file(_write(tmp_path, "t.obj", TRI + "f 1 2 3\n"), normals="gouraud")


# --------------------------------------------------------------------------- primitives


@pytest.mark.parametrize("name,params,faces", [
    ("sphere", {}, 1280),
    ("sphere", {"subdivisions": 0, "radius": 2.0}, 20),
    ("torus", {}, 2 * 48 * 24),
    ("torus", {"segments": 5, "minor_segments": 4}, 40),
    ("teapot", {}, 15704),
])
def test_primitives_closed_with_unit_normals(name, params, faces):
    m = make_primitive(name, params)
    assert len(m.faces) == faces and m.name == name and _closed(m) and _unit(m.normals)
    assert m.stats["normals_source"] == "smooth" and m.stats["degenerate_skipped"] == 0
    # outward: the volume is positive (in _closed) and the normals agree with the winding
    p = m.positions[m.faces]
    fn = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    agree = np.einsum("ij,ij->i", m.normals[m.faces].sum(axis=1), fn) > 0
    assert agree.mean() > 0.99


def test_primitive_params():
    s = make_primitive("sphere", {"radius": 2.5, "subdivisions": 1})
    assert np.allclose(np.linalg.norm(s.positions, axis=1), 2.5)
    t = make_primitive("torus", {"major_radius": 2.0, "minor_radius": 0.5})
    lo, hi = t.bounds()
    assert np.allclose(lo, [-2.5, -0.5, -2.5], atol=1e-3) and np.allclose(hi, [2.5, 0.5, 2.5], atol=1e-3)
    tp = make_primitive("teapot", {"size": 3.0})
    lo, hi = tp.bounds()
    assert np.isclose((hi - lo).max(), 6.0) and np.allclose((lo + hi) / 2, 0.0, atol=1e-12)
    with pytest.raises(MeshError, match="subdivisions"):
        make_primitive("sphere", {"subdivisions": 99})
    with pytest.raises(MeshError, match="primitive"):
        make_primitive("cone", {})


def test_teapot_matches_archive_obj(shared_meshes):
    """The shipped npz is the archive's teapot: same triangles, smooth normals by the same rule."""
    obj = load_mesh_file(shared_meshes / "teapot" / "teapot.obj")
    tp = make_primitive("teapot", {})
    assert len(tp.positions) == len(obj.positions) and (tp.faces == obj.faces).all()
    lo, hi = obj.bounds()
    scaled = (obj.positions - (lo + hi) / 2) * (2 / (hi - lo).max())
    assert np.allclose(tp.positions, scaled, atol=1e-6)
    assert np.einsum("ij,ij->i", tp.normals, obj.normals).min() > 0.9999


def test_teapot_flat_and_load_mesh():
    m = load_mesh(MeshRef(None, "teapot", {"size": 1.0}), normals="flat")
    assert len(m.positions) == 3 * 15704 and m.stats["normals_source"] == "flat"


def test_load_mesh_by_path(tmp_path):
    p = _write(tmp_path, "t.obj", TRI + "f 1 2 3\n")
    m = load_mesh(MeshRef(p, None, {}))
    assert m.name == "t.obj" and np.allclose(m.normals, [0, 0, 1])


def test_obj_with_bom_keeps_its_first_line_and_utf16_is_named(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    p = tmp_path / "bom.obj"
    p.write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert load_mesh_file(p).positions.shape == (3, 3)
    p.write_bytes(b"# caf\xe9 (latin-1 comment)\n" + text.encode())  # bytes outside UTF-8 in a comment: fine
    assert load_mesh_file(p).positions.shape == (3, 3)
    for name, data in (("u16.obj", text.encode("utf-16")), ("u16.ply", "ply\nformat ascii 1.0\n".encode("utf-16"))):
        with pytest.raises(MeshError, match=rf"{name}: .*UTF-16 text.*save it as UTF-8"):
            load_mesh_file(_write_bytes(tmp_path, name, data))


def _write_bytes(tmp_path, name, data):
    p = tmp_path / name
    p.write_bytes(data)
    return p


def test_directory_as_mesh_path(tmp_path):
    (tmp_path / "x.obj").mkdir()
    for p in (tmp_path / "x.obj", tmp_path):
        with pytest.raises(MeshError, match="is a directory, not a mesh file"):
            load_mesh_file(p)


def test_positions_beyond_float32_are_refused(tmp_path):
    p = _write(tmp_path, "big.obj", "v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(MeshError, match=r"big\.obj: 1 vertex position\(s\) are beyond float32 range"):
        load_mesh_file(p)
