"""The `truth` reference (issue 24): the analytic surface's normal at every pixel of a sphere or torus.

Geometry the tests hold it to. Let P be the pixel's interpolated triangle point (barycentrics b_i of the
vertices P_i, perspective-correct) and n(P) the analytic normal there (sphere: P - c; torus: P minus the
closest point of the tube's centre circle). Phong interpolates the vertex normals N_i with the same b_i.

- Sphere: n is linear in P, so with exact vertex normals (N_i = P_i / r) Phong's normal is n(P) itself:
  phong == truth everywhere, to rounding. The icosphere's smooth (area-weighted) normals are exact at
  subdivision 1 (every vertex is symmetric) and at the 12 icosahedron vertices of any subdivision; elsewhere
  the area weighting is off by O(h) at the irregular vertices, so phong's error against truth falls like h
  (max halves as the edge halves), and its mean somewhat faster (the irregular patches shrink).
- Torus: n is not linear in P; interpolating a smooth function linearly over a triangle of edge h is off by
  O(h^2) (the vertex normals of the torus grid are exact to O(h^2) as well), so phong's error against truth
  falls like h^2: a quarter per halving of the edge, in mean, p99 and max.
"""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import shadelab
from shadelab.analytic import true_normals, turns_into_itself
from shadelab.errors import SceneError
from shadelab.metrics import compare
from shadelab.scene import default_scene

ALL = ["flat", "gouraud", "phong", "phong-scalar", "slerp", "binary:k=1", "binary:k=2,tail=exact",
       "binary:k=5", "equal-angle"]


def primitive_scene(mesh: dict, size: int = 64, **changes):
    sections = {"camera": {"eye": [0.0, 1.6, 2.7], "target": [0.0, 0.0, 0.0], "fov_y_deg": 40.0},
                "transform": {"scale": [1, 1, 1], "rotate_deg": [0, 0, 0], "translate": [0, 0, 0]}, **changes}
    return default_scene().with_changes(mesh=mesh, **sections).with_image_size(size, size)


def phong_vs_truth(sc) -> dict:
    with shadelab.Renderer(sc) as r:
        return compare(r.render("phong"), r.render("truth"))


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "shadelab", *map(str, args)], capture_output=True, text=True,
                          timeout=900)


# --------------------------------------------------------------------------- the geometry


def test_phong_is_truth_on_a_sphere_whose_vertex_normals_are_exact():
    sc = primitive_scene({"primitive": "sphere", "subdivisions": 1}, 96)
    mesh = shadelab.load_mesh(sc.mesh)
    assert np.abs(mesh.normals - true_normals("sphere", 0, mesh.positions)).max() < 1e-12  # exact normals
    m = phong_vs_truth(sc)
    assert m["pixels"] > 2000 and m["coverage_mismatch"] == 0
    assert m["angle_max_deg"] < 1e-3  # float32 rounding; the faceted sphere has > 10° between its faces


@pytest.mark.parametrize("mesh, vertex", [({"primitive": "sphere", "subdivisions": 3}, 0),
                                          ({"primitive": "torus", "segments": 24}, 0)])
def test_phong_equals_truth_at_a_vertex_whose_normal_is_analytic(mesh, vertex):
    """The camera looks at the vertex along its normal, so it lies at the centre of the middle pixel of an
    odd-sized image: there phong's normal is the vertex's (barycentrics 1, 0, 0), truth's the analytic one."""
    m = shadelab.load_mesh(default_scene().with_changes(mesh=mesh).mesh)
    p = m.positions[vertex]
    n = true_normals(mesh["primitive"], 1.0, p[None])[0]
    assert np.degrees(np.arccos(min(1.0, float(n @ m.normals[vertex])))) < 1e-6  # analytic by symmetry
    sc = default_scene().with_changes(mesh=mesh, camera={"eye": (p + 2.0 * n).tolist(), "target": p.tolist(),
                                                         "up": [0.3, 1.0, 0.1]},
                                      transform={"scale": [1, 1, 1], "rotate_deg": [0, 0, 0],
                                                 "translate": [0, 0, 0]}).with_image_size(65, 65)
    with shadelab.Renderer(sc) as r:
        ph, tr = r.render("phong"), r.render("truth")
    ang = shadelab.metrics.angle_map_deg(ph, tr)
    assert ang[32, 32] < 2e-3
    assert np.nanmax(ang) > 50 * max(float(ang[32, 32]), 1e-4)  # elsewhere they differ


def _rates(levels):
    errs = [phong_vs_truth(primitive_scene(mesh, 256)) for mesh in levels]
    return [{k: a[k] / b[k] for k in ("angle_mean_deg", "angle_p99_deg", "angle_max_deg")}
            for a, b in zip(errs, errs[1:])], errs


def test_phong_converges_to_truth_on_the_torus_like_the_square_of_the_edge():
    ratios, errs = _rates([{"primitive": "torus", "segments": n, "minor_segments": n // 2} for n in (24, 48, 96)])
    for r in ratios:  # the edge halves: the error quarters (h^2)
        for k, v in r.items():
            assert 3.5 < v < 4.5, (k, ratios, errs)
    assert errs[-1]["angle_max_deg"] < 0.3


def test_phong_converges_to_truth_on_the_sphere_like_the_edge():
    ratios, errs = _rates([{"primitive": "sphere", "subdivisions": s} for s in (3, 4, 5)])
    for r in ratios:  # the edge halves: the max halves (h: the area-weighted normals at irregular vertices)
        assert 1.7 < r["angle_max_deg"] < 2.3, (ratios, errs)
        assert r["angle_mean_deg"] > r["angle_max_deg"]  # the mean falls faster
    assert errs[-1]["angle_max_deg"] < 0.25


def test_every_method_against_truth_is_finite_and_not_negative():
    sc = primitive_scene({"primitive": "torus", "segments": 16}, 64)
    with shadelab.Renderer(sc) as r:
        truth = r.render("truth")
        assert np.abs(np.linalg.norm(truth.normal[truth.mask], axis=-1) - 1).max() < 1e-5
        for m in ALL:
            acc = compare(r.render(m), truth)
            assert acc["pixels"] > 1000 and acc["coverage_mismatch"] == 0, m
            figures = [v for k, v in acc.items() if k != "psnr_db"]
            assert all(np.isfinite(v) and v >= 0 for v in figures if v is not None), (m, acc)
            assert (acc["angle_max_deg"] is None) == (m in ("flat", "gouraud")), (m, acc)
            if m not in ("flat", "gouraud"):
                assert acc["angle_max_deg"] > 0.5, (m, acc)  # 16 segments: far from the surface


def test_a_non_uniform_scale_gets_the_scaled_surface_normal():
    """An ellipsoid (the sphere scaled 2, 1, 1, turned): truth uses the inverse transpose, so on a fine
    sphere phong (whose vertex normals go through it too) stays close; the radial direction of the world
    point (what a forgotten inverse transpose would give) is degrees away."""
    sc = primitive_scene({"primitive": "sphere", "subdivisions": 5}, 96,
                         transform={"scale": [2.0, 1.0, 1.0], "rotate_deg": [10, 30, 0], "translate": [0.2, 0, 0]})
    sc = sc.with_camera(eye=[0.0, 1.0, 5.0])
    m = phong_vs_truth(sc)
    assert m["angle_mean_deg"] < 0.1 and m["angle_max_deg"] < 0.5, m
    assert not turns_into_itself(sc) and turns_into_itself(primitive_scene({"primitive": "torus"}))


def test_truth_shades_like_phong_where_their_normals_agree():
    """Same coverage and depth, same lighting: on the exact sphere the colours agree to rounding."""
    sc = primitive_scene({"primitive": "sphere", "subdivisions": 1}, 64)
    with shadelab.Renderer(sc) as r:
        ph, tr = r.render("phong"), r.render("truth")
    assert (ph.mask == tr.mask).all() and (ph.depth == tr.depth).all()
    assert shadelab.image_diff(ph, tr)["level_max"] <= 1


# --------------------------------------------------------------------------- the API and the commands


def test_compare_takes_truth_by_name_with_the_scene():
    sc = primitive_scene({"primitive": "torus", "segments": 24}, 48)
    with shadelab.Renderer(sc) as r:
        frame, truth = r.render("slerp"), r.render("truth")
    assert shadelab.compare(frame, "truth", scene=sc) == compare(frame, truth)
    with pytest.raises(shadelab.ShadelabError, match="give scene="):
        shadelab.compare(frame, "truth")
    teapot = default_scene().with_image_size(48, 48)
    with pytest.raises(SceneError, match="the primitive 'teapot' is not an analytic primitive"):
        shadelab.compare(shadelab.render(teapot, "phong"), "truth", scene=teapot)
    with pytest.raises(SceneError, match="not an analytic primitive"):
        shadelab.compare_methods(teapot, ["phong"], reference="truth", ops=False)


def test_compare_methods_against_truth_renders_truth_once_per_frame_and_leaves_phong_alone():
    sc = primitive_scene({"primitive": "torus", "segments": 24}, 48)
    cmp = shadelab.compare_methods(sc, ["phong", "slerp"], reference="truth", ops=False, progress=False)
    assert cmp.reference == "truth" and list(cmp.frames) == ["truth", "phong", "slerp"]
    assert cmp.metrics["phong"]["angle_max_deg"] > 0.1
    default = shadelab.compare_methods(sc, ["phong", "slerp"], ops=False, progress=False)
    assert default.reference == "phong" and "truth" not in default.frames
    assert default.metrics["phong"]["angle_max_deg"] == 0.0


def test_cli_compare_and_animate_against_truth(tmp_path):
    out = tmp_path / "cmp"
    r = run_cli("compare", "examples/torus.json", "-m", "phong,slerp", "--reference", "truth", "--width", 48,
                "--height", 48, "--no-ops", "-o", out)
    assert r.returncode == 0, r.stderr
    assert "3 methods against truth" in r.stdout
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["reference"] == "truth"
    video, mj = tmp_path / "a.gif", tmp_path / "a.json"
    r = run_cli("animate", "examples/torus.json", "-m", "phong,slerp", "--reference", "truth", "--motion",
                "object", "--frames", 4, "--degrees", 4, "--width", 40, "--height", 40, "-o", video,
                "--metrics-json", mj)
    assert r.returncode == 0, r.stderr
    got = json.loads(mj.read_text())
    assert got["reference"] == "truth" and got["methods"]["phong"]["temporal_mean"] > 0
    assert "temporal error vs truth" in r.stdout


@pytest.mark.parametrize("args", [
    ["compare", "--reference", "truth", "--width", 32, "--height", 32, "--no-ops"],
    ["animate", "--reference", "truth", "--frames", 2, "--width", 32, "--height", 32],
    ["render", "examples/bunny.json", "-m", "truth", "--width", 32, "--height", 32],
])
def test_cli_truth_on_a_mesh_that_is_no_primitive_is_one_line(args, tmp_path):
    r = run_cli(*args, "-o", tmp_path / ("x.png" if args[0] == "render" else "x.mp4" if args[0] == "animate"
                                         else "x"))
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "not an analytic primitive" in lines[0] and "Traceback" not in r.stderr
    assert not (tmp_path / "x.mp4").exists() and not (tmp_path / "x.png").exists()


def test_object_motion_measures_the_temporal_error_only_against_truth():
    sc = primitive_scene({"primitive": "torus", "segments": 24}, 40)
    a = shadelab.animate(sc, ["truth", "phong", "slerp"], frames=3, motion="object", degrees=3,
                         reference="truth", progress=False)
    assert a.metrics["phong"]["temporal_mean"] > 0 and not a.notes
    # the surface turns into itself: truth's image nearly stands still (its point is the triangle point taken
    # to the surface, which moves by O(h^2) as the mesh turns; and the silhouette moves), phong's crawls
    both = a.frames["truth"][0].any(axis=-1) & a.frames["truth"][1].any(axis=-1)
    change = {m: np.abs(a.frames[m][1].astype(int) - a.frames[m][0]).max(axis=-1)[both] for m in ("truth", "phong")}
    assert change["truth"].mean() < change["phong"].mean(), {m: v.mean() for m, v in change.items()}
    b = shadelab.animate(sc, ["phong", "slerp"], frames=3, motion="object", degrees=3, keep_frames=False,
                         progress=False)
    assert b.metrics["slerp"]["temporal_mean"] is None and "not measured" in b.notes[0]


def test_sweep_measures_primitives_against_truth_and_gives_error_rows_for_files():
    from shadelab.sweep import plan
    from shadelab.sweep.task import run_task

    from conftest import mesh_path

    cube = str(mesh_path("cube/cube.obj"))
    assert plan.find_meshes(["primitive:torus,segments=24", cube])[-1] == plan.Path("primitive:torus,segments=24")
    with pytest.raises(shadelab.ShadelabError, match="segments"):
        plan.find_meshes(["primitive:torus,segments=2"])
    task = plan.Task("primitive:torus,segments=24", 1, 0, (0.0, 0.25, 1.0), 40, ("phong", "slerp"), "truth")
    rows = run_task(task)
    assert [r["error"] for r in rows] == [None, None] and rows[0]["angle_max_deg"] > 0.1
    assert rows[0]["faces"] == 24 * 12 * 2
    bad = run_task(plan.Task(cube, 1, 0, (0.0, 0.25, 1.0), 40, ("phong",), "truth"))
    assert "not an analytic primitive" in bad[0]["error"] and bad[0].get("angle_max_deg") is None


def test_viewer_error_views_against_truth_on_a_primitive_only():
    from starlette.testclient import TestClient

    from shadelab.viewer import FrameSource, create_app

    torus = FrameSource(primitive_scene({"primitive": "torus", "segments": 24}, 48))
    teapot = FrameSource(default_scene().with_image_size(48, 48))
    try:
        with TestClient(create_app(torus)) as c:
            assert c.get("/api/scene").json()["references"] == ["phong", "truth"]
            vs_truth = c.get("/api/frame", params={"method": "phong", "view": "angle", "reference": "truth"})
            vs_phong = c.get("/api/frame", params={"method": "phong", "view": "angle"})
            assert vs_truth.status_code == 200 and float(vs_truth.headers["X-Scale-Max"]) > 0
            assert vs_phong.status_code == 200 and vs_truth.content != vs_phong.content
        with TestClient(create_app(teapot)) as c:
            assert c.get("/api/scene").json()["references"] == ["phong"]
            r = c.get("/api/frame", params={"method": "phong", "view": "error", "reference": "truth"})
            assert r.status_code == 400 and "reference" in r.text and "not an analytic primitive" in r.text
            assert c.get("/api/frame", params={"method": "phong", "view": "error"}).status_code == 200
    finally:
        torus.close()
        teapot.close()


def test_ops_paper_row_for_kuijk_and_blake_comes_from_the_committed_run():
    import copy
    from importlib import resources

    from shadelab.ops.claims import literature_claims

    (row,) = literature_claims()
    assert "Kuijk & Blake 1989" in row["claim"] and row["verdict"] == "does not hold"
    assert "fewer in 0, more in 0, the same (within 5%) in 12 of 12" in row["measured"]
    study = json.loads(resources.files("shadelab").joinpath("data/truth_study.json").read_text())
    committed = json.loads(open("benchmarks/results/truth_study.json").read())
    assert len(study["cases"]) == len(committed["cases"]) == 12  # sphere, torus x 3 levels x 2 sizes
    for c, full in zip(study["cases"], committed["cases"]):
        assert c["linear_temporal_mean"] == full["object"]["phong"]["temporal_mean"]
        assert c["angular"]["slerp"]["temporal_mean"] == full["object"]["slerp"]["temporal_mean"]
    lo = min(c["angular"]["slerp"]["temporal_mean"] / c["linear_temporal_mean"] for c in study["cases"])
    assert f"slerp / phong {lo:.3f}" in row["measured"]
    # the verdict follows the figures: angular halved everywhere holds, in one case only "holds where"
    better = copy.deepcopy(study)
    for c in better["cases"]:
        for m in c["angular"].values():
            m["temporal_mean"] = c["linear_temporal_mean"] / 2
    assert literature_claims(better)[0]["verdict"] == "holds"
    one = copy.deepcopy(study)
    for m in one["cases"][0]["angular"].values():
        m["temporal_mean"] = one["cases"][0]["linear_temporal_mean"] / 2
    assert literature_claims(one)[0]["verdict"] == f"holds where {study['cases'][0]['mesh']} at 256²"
