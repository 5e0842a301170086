"""The draw order (shadelab.mesh.order): same triangles, compact vertex use, cached until the mesh changes."""
import numpy as np
import pytest

from shadelab import render
from shadelab.mesh import Mesh, make_primitive
from shadelab.mesh.order import draw_mesh, fingerprint
from shadelab.scene import default_scene


def _triangles(positions, faces):
    """Each face as a sorted tuple of its corner positions, the list sorted: order-free comparison."""
    tri = positions[faces].round(12)
    return sorted(tuple(sorted(map(tuple, t))) for t in tri)


def _sphere():
    return make_primitive("sphere", {"subdivisions": 3})


def test_same_triangles_and_face_ids():
    m = _sphere()
    d = draw_mesh(m)
    assert d.faces.shape == m.faces.shape
    assert _triangles(d.positions, d.faces) == _triangles(m.positions, m.faces)
    assert sorted(d.face_ids.tolist()) == list(range(len(m.faces)))
    # face_ids maps each drawn face back to the source face with the same corners
    assert np.array_equal(d.positions[d.faces], m.positions[m.faces[d.face_ids]])
    assert np.array_equal(d.normals[d.faces], m.normals[m.faces[d.face_ids]])


def test_vertices_renumbered_by_first_use():
    m = _sphere()
    d = draw_mesh(m)
    first = []
    seen = set()
    for v in d.faces.reshape(-1).tolist():
        if v not in seen:
            seen.add(v)
            first.append(v)
    assert first == list(range(len(first))) and len(first) == len(d.positions)


def test_unreferenced_vertices_dropped():
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]], float)
    m = Mesh(pos, np.tile([0.0, 0.0, 1.0], (4, 1)), np.array([[0, 1, 2]], np.int32), "tri")
    d = draw_mesh(m)
    assert len(d.positions) == 3 and d.faces.tolist() == [[0, 1, 2]]


def test_cached_until_arrays_change():
    m = _sphere()
    d = draw_mesh(m)
    assert draw_mesh(m) is d
    m.positions[0, 0] += 1e-3  # in place: the fingerprint changes
    d2 = draw_mesh(m)
    assert d2 is not d and np.array_equal(d2.positions[d2.faces], m.positions[m.faces[d2.face_ids]])
    m.faces = m.faces[::-1].copy()  # a new array
    assert draw_mesh(m) is not d2


def test_fingerprint_sees_swaps_and_odd_sizes():
    a = np.arange(12, dtype=np.int32).reshape(4, 3)
    b = a[[1, 0, 2, 3]]
    assert fingerprint(a) != fingerprint(b)
    odd = np.arange(3, dtype=np.uint8)  # 3 bytes: padded to a word
    assert fingerprint(odd) != fingerprint(np.array([0, 1, 3], np.uint8))


@pytest.mark.parametrize("method", ["phong", "gouraud", "binary:k=2"])
def test_image_independent_of_file_face_order(method):
    """A closed mesh without overlapping faces renders the same image whatever order its file lists the
    faces and vertices in (the draw order is computed from the geometry)."""
    sc = default_scene().with_image_size(96, 96)
    from shadelab.mesh import load_mesh

    m = load_mesh(sc.mesh, sc.normals)
    rng = np.random.default_rng(1)
    fperm = rng.permutation(len(m.faces))
    vperm = rng.permutation(len(m.positions))
    inv = np.empty_like(vperm)
    inv[vperm] = np.arange(len(vperm))
    shuffled = Mesh(m.positions[vperm], m.normals[vperm], inv[m.faces[fperm]].astype(np.int32), m.name, m.stats)
    a = render(sc, method, mesh=m)
    b = render(sc, method, mesh=shuffled)
    assert a.stats.pixels_shaded > 1000
    assert np.array_equal(a.mask, b.mask)
    assert np.abs(a.color - b.color).max() <= 1e-6
