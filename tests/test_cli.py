"""The command line as a user meets it: every item of issue 12, each through the real `shadelab` command in
a subprocess. Bad input is one line on stderr and exit status 2, checked before anything is rendered;
outputs are what was asked for."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

import shadelab

from conftest import gl_status, one_line_error

SCENE = {"version": 1, "mesh": {"primitive": "sphere", "subdivisions": 1},
         "camera": {"eye": [0, 0, 3], "target": [0, 0, 0]}, "image": {"width": 24, "height": 16}}


def run_cli(*args, cwd=None, env=None, timeout=600):
    return subprocess.run([sys.executable, "-m", "shadelab", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=timeout)


def run_many(*calls):
    """Run independent commands side by side (each call: the arguments of one `run_cli`); their results."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(len(calls)) as pool:
        return list(pool.map(lambda args: run_cli(*args), calls))




def write_scene(path: Path, d=None, **over) -> Path:
    path.write_text(json.dumps({**(SCENE if d is None else d), **over}))
    return path


# ---------------------------------------------------------------------------------------- crashes


@pytest.mark.parametrize("case", ["o-dir", "o-under-file", "o-proc", "stats-under-file", "stats-is-o",
                                  "compare-o-file"])
def test_every_output_path_is_checked_before_rendering(tmp_path, case):
    """-o DIR, -o FILE/x.png, -o /proc/x/y.png, --stats-json where no file can be, compare -o FILE: one line
    naming the path and the reason, and nothing rendered or written (the PNG neither)."""
    afile = tmp_path / "afile"
    afile.write_text("")
    png = tmp_path / "out.png"
    args, bad, why = {
        "o-dir": (["render", "-o", tmp_path], tmp_path, "is a directory"),
        "o-under-file": (["render", "-o", afile / "x.png"], afile / "x.png", "is a file, not a folder"),
        "o-proc": (["render", "-o", "/proc/x/y.png"], "/proc/x/y.png", "folder /proc/x does not exist"),
        "stats-under-file": (["render", "-o", png, "--stats-json", afile / "s.json"], afile / "s.json",
                             "is a file, not a folder"),
        "stats-is-o": (["render", "-o", png, "--stats-json", "out.png"], "--stats-json out.png",  # cwd: tmp_path
                       "the same file as -o"),
        "compare-o-file": (["compare", "-o", afile, "-m", "phong,gouraud"], afile, "not a directory"),
    }[case]
    r = run_cli(*args, "--width", 16, "--height", 16, cwd=tmp_path)
    one_line_error(r, str(bad), why)
    assert not png.exists() and r.stdout == ""


def test_a_number_python_cannot_convert_names_its_key(tmp_path):
    p = tmp_path / "s.json"
    p.write_text(json.dumps(SCENE).replace('"eye": [0, 0, 3]', '"eye": [0, 0, ' + "7" * 5000 + "]"))
    line = one_line_error(run_cli("render", p, "-o", tmp_path / "x.png"), "camera.eye[2]", "5000 digits", str(p))
    assert "set_int_max_str_digits" not in line


# ---------------------------------------------------------------------------------- wrong results


def test_the_image_format_is_the_one_the_extension_names(tmp_path):
    r, gif, noext = run_many(("render", "-o", tmp_path / "x.jpg", "--width", 32, "--height", 24),
                             ("render", "-o", tmp_path / "x.gif"), ("render", "-o", tmp_path / "noext"))
    assert r.returncode == 0, r.stderr
    with Image.open(tmp_path / "x.jpg") as im:
        assert im.format == "JPEG" and im.size == (32, 24)
    one_line_error(gif, "x.gif", ".gif is not an image format")
    one_line_error(noext, "noext", "no file extension")
    assert not (tmp_path / "x.gif").exists() and not (tmp_path / "noext").exists()
    # the API writes what the CLI writes: each extension its own format
    f = shadelab.render(shadelab.Scene.from_dict(SCENE))
    for ext, fmt in ((".webp", "WEBP"), (".tif", "TIFF"), (".tiff", "TIFF"), (".bmp", "BMP"), (".jpeg", "JPEG"),
                     (".PNG", "PNG")):
        with Image.open(f.save(tmp_path / f"y{ext}")) as im:
            assert im.format == fmt, ext
    with pytest.raises(shadelab.ShadelabError, match="no file extension"):
        f.save(tmp_path / "y")


def test_a_missing_output_folder_is_an_error_not_created(tmp_path):
    r = run_cli("render", "-o", tmp_path / "no" / "such" / "x.png")
    one_line_error(r, f"folder {tmp_path / 'no'} does not exist")
    assert not (tmp_path / "no").exists()
    f = shadelab.render(shadelab.Scene.from_dict(SCENE))
    with pytest.raises(shadelab.ShadelabError, match="does not exist"):
        f.save(tmp_path / "no" / "x.png")
    assert not (tmp_path / "no").exists()


@pytest.mark.parametrize("over,key", [
    ({"material": {"shininess": 1e300}}, "material.shininess"),
    ({"lights": [{"type": "point", "position": [1, 1, 3], "color": [1, 1e39, 1]}]}, "lights[0].color[1]"),
    ({"lights": [{"type": "point", "position": [1, 1, 3], "color": [3e38, 1, 1]}] * 2}, "lights[1].color[0]"),
])
def test_values_that_overflow_float32_are_rejected_with_their_key(tmp_path, over, key):
    p = write_scene(tmp_path / "s.json", **over)
    one_line_error(run_cli("render", p, "-o", tmp_path / "x.png"), key + ":", "float32")
    assert not (tmp_path / "x.png").exists()


def test_near_far_without_depth_precision_warns_in_one_line_and_renders(tmp_path):
    """near 1e-10, far 1e3: past 1.7e-3 from the eye every surface gets depth 1.0 and fails the depth
    test, so nothing is drawn, as OpenGL draws nothing: one warning line naming the keys and the ratio (and
    the line every empty frame gets, saying nothing is visible)."""
    p = write_scene(tmp_path / "s.json", camera={"eye": [0, 0, 3], "target": [0, 0, 0], "near": 1e-10, "far": 1e3})
    calls = [("render", p, "-o", tmp_path / "x.png", "--stats-json", tmp_path / "stats.json"),
             ("render", write_scene(tmp_path / "ok.json"), "-o", tmp_path / "y.png")]
    if gl_status()[0]:
        calls.append(("render", p, "--backend", "opengl", "-o", tmp_path / "gl.png", "--stats-json",
                      tmp_path / "gl.json"))
    r, ok, *gl = run_many(*calls)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 2 and lines[0].startswith("shadelab: warning: camera.far / camera.near = 1e+13"), lines
    assert lines[1].startswith("shadelab: warning: camera: nothing is visible, 0 pixels shaded"), lines
    assert json.loads((tmp_path / "stats.json").read_text())["pixels_shaded"] == 0
    assert ok.returncode == 0 and ok.stderr == "", ok.stderr  # an ordinary ratio says nothing
    for g in gl:
        assert g.returncode == 0 and json.loads((tmp_path / "gl.json").read_text())["pixels_shaded"] == 0, g.stderr


def test_duplicate_keys_are_errors(tmp_path):
    text = json.dumps(SCENE)
    dup_camera, dup_param = tmp_path / "dup.json", tmp_path / "dup2.json"
    dup_camera.write_text(text[:-1] + ', "camera": {"eye": [0, 0, 5], "target": [0, 0, 0]}}')
    dup_param.write_text(text.replace('"subdivisions": 1', '"subdivisions": 1, "subdivisions": 2'))
    r = run_many(("render", "-m", "binary:k=2,k=3", "-o", tmp_path / "x.png"),
                 ("compare", "-m", "phong,binary:k=2,k=3", "-o", tmp_path / "c"),
                 ("render", dup_camera, "-o", tmp_path / "x.png"), ("scene", dup_param))
    one_line_error(r[0], "'k' given twice")
    one_line_error(r[1], "'k' given twice")
    one_line_error(r[2], "camera: given twice", str(dup_camera))
    one_line_error(r[3], "mesh.subdivisions: given twice")
    assert not (tmp_path / "x.png").exists() and not (tmp_path / "c").exists()


def test_help_text_is_not_eaten_by_markup_and_flags_show_as_flags():
    render, compare = run_many(("render", "--help"), ("compare", "--help"))
    assert render.returncode == 0 and "shadelab[gl]" in render.stdout and "\\[" not in render.stdout, render.stdout
    opens = [line for line in compare.stdout.splitlines() if "--open" in line]
    assert opens and all("<bool>" not in line and "BOOLEAN" not in line for line in opens), opens


# ------------------------------------------------------------------------------------ rough edges


def test_a_directory_as_mesh_path_is_named_as_one(tmp_path):
    (tmp_path / "x.obj").mkdir()
    scenes = [write_scene(tmp_path / f"s{i}.json", mesh={"path": path}) for i, path in enumerate(("x.obj", "."))]
    for r in run_many(*[("scene", p) for p in scenes]):
        one_line_error(r, "mesh.path:", "is a directory")


def test_scene_files_in_utf8_with_bom_load_and_other_encodings_are_named(tmp_path):
    text = json.dumps(SCENE)
    bom, u16, latin1 = tmp_path / "bom.json", tmp_path / "u16.json", tmp_path / "latin1.json"
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode())
    u16.write_bytes(text.encode("utf-16"))
    latin1.write_bytes(text.replace("sphere", "sph\u00e9re").encode("latin-1"))
    r = run_many(("scene", bom), ("scene", u16), ("scene", latin1))
    assert r[0].returncode == 0 and json.loads(r[0].stdout)["mesh"]["primitive"] == "sphere", r[0].stderr
    assert "codec" not in one_line_error(r[1], str(u16), "UTF-16", "save it as UTF-8")
    one_line_error(r[2], str(latin1), "not UTF-8 text", "line 1")


def test_compare_open_says_when_no_browser_opened(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "BROWSER")}
    env["PATH"] = str(tmp_path)  # no browser to be found
    r = run_cli("compare", "-m", "phong,gouraud", "--no-ops", "--width", 16, "--height", 16, "-o", tmp_path / "c",
                "--open", env=env)
    assert r.returncode == 0, r.stderr
    assert "no browser could be opened" in r.stderr and str(tmp_path / "c" / "index.html") in r.stderr


def test_compare_bench_must_be_a_bench_report(tmp_path):
    p = write_scene(tmp_path / "scene.json")
    one_line_error(run_cli("compare", "--bench", p, "-o", tmp_path / "c"), str(p), "not a shadelab bench report")
    assert not (tmp_path / "c").exists()


def test_version_and_python_m_shadelab():
    r = run_cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"shadelab {shadelab.__version__}", r


def test_scene_file_with_default_is_refused(tmp_path):
    one_line_error(run_cli("scene", write_scene(tmp_path / "s.json"), "--default"), "not both")


def test_methods_prints_choices_as_a_user_reads_them():
    r = run_cli("methods")
    assert r.returncode == 0 and "extend|exact" in r.stdout and "['" not in r.stdout, r.stdout
    # the project's issue numbers mean nothing to a user (`truth` once said "the reference of issue 24")
    assert not re.search(r"\bissue\s*#?\d", r.stdout, re.I), r.stdout


def test_no_user_visible_text_of_the_package_cites_an_issue_number():
    """Method summaries, help texts, messages, pages: no "issue 24" in a string literal of the package (a
    comment or docstring may say where a rule came from; a user never reads those)."""
    import ast

    pkg = Path(shadelab.__file__).parent
    found = []
    for f in sorted(pkg.rglob("*")):
        if f.suffix == ".py":
            tree = ast.parse(f.read_text())
            docs = {id(n.body[0].value) for n in ast.walk(tree)
                    if isinstance(n, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
                    and n.body and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
            texts = [(n.lineno, n.value) for n in ast.walk(tree)
                     if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs]
        elif f.suffix in {".js", ".html", ".css", ".j2", ".txt"}:
            texts = [(i, line) for i, line in enumerate(f.read_text().splitlines(), 1)
                     if not line.lstrip().startswith(("//", "/*", "*"))]
        else:
            continue
        found += [f"{f.relative_to(pkg)}:{i}: {t!r}" for i, t in texts if re.search(r"\bissue\s*#?\d", t, re.I)]
    assert not found, "\n".join(found)


def test_usage_errors_are_one_line(tmp_path):
    bogus, width = run_many(("render", "--bogus"), ("render", "--width", "abc"))
    one_line_error(bogus, "--bogus", "--help")
    one_line_error(width, "--width")


def test_dir_lists_the_lazy_names():
    r = subprocess.run([sys.executable, "-c", "import shadelab; print(' '.join(dir(shadelab)))"],
                       capture_output=True, text=True)
    assert {"render", "load_scene", "compare", "compare_methods", "Renderer"} <= set(r.stdout.split()), r.stdout


def _fits_80_columns(text: str) -> None:
    lines = text.splitlines()
    assert lines and max(len(line) for line in lines) <= 80, max(lines, key=len)
    assert "…" not in text  # rich's mark of a cut word


def test_bench_table_fits_80_columns_keeps_brackets_and_says_only_what_it_knows():
    """Through a pipe (80 columns): method names whole, the title's [min-max] kept, no `(None threading)`
    (numba has not picked a layer in a normalization-only run) and no first-call column of zeros."""
    r = run_cli("bench", "--quick", "--suite", "normalization", "--rounds", 1, "--methods",
                "phong-scalar,phong,binary:k=2,tail=exact")
    assert r.returncode == 0, r.stderr
    _fits_80_columns(r.stdout)
    assert "median [min-max]" in r.stdout and "None" not in r.stdout and "1st call" not in r.stdout
    words = set(r.stdout.split())
    assert {"phong-scalar", "phong", "binary:k=2,", "tail=exact"} <= words, words
    assert r.stdout.splitlines()[0].strip(), "the output starts with a blank line"
    # the table of the fastest binary of each layout names the layout of each binary row
    first, best = r.stdout.split("the paper's method at its best")
    assert "layout=" not in first and "layout=scalar" in best.split()
    assert best.count("layout=") == best.count("binary:")


def test_ops_tables_fit_80_columns_without_breaking_words():
    paper, table = run_many(("ops", "--paper", "--no-measure"), ("ops", "-m", "phong-scalar", "-m", "slerp"))
    assert paper.returncode == 0 and table.returncode == 0, paper.stderr + table.stderr
    for r in (paper, table):
        _fits_80_columns(r.stdout)
    for word in ("multiplication", "normalisation", "spans/scalar.py:normalize3;", "high-performance"):
        assert word in paper.stdout.split(), word
    assert {"phong-scalar", "slerp", "interpolate", "normalize"} <= set(table.stdout.split())


def run_in_terminal(*args, timeout=120):
    """Run `shadelab ARGS` with stdout and stderr on a pseudo-terminal; (exit status, what it printed)."""
    import pty
    import select

    leader, follower = pty.openpty()
    p = subprocess.Popen([sys.executable, "-m", "shadelab", *map(str, args)], stdin=follower, stdout=follower,
                         stderr=follower, close_fds=True)
    os.close(follower)
    out = b""
    while select.select([leader], [], [], timeout)[0]:
        try:
            chunk = os.read(leader, 65536)
        except OSError:  # the follower side closed
            break
        if not chunk:
            break
        out += chunk
    os.close(leader)
    return p.wait(timeout=timeout), out.decode(errors="replace")


def test_ops_shows_progress_on_a_terminal_only():
    rc, out = run_in_terminal("ops", "--span", 100, "-m", "phong")
    assert rc == 0 and "counting operations" in out, out[:500]
    piped = run_cli("ops", "--span", 100, "-m", "phong")
    assert piped.returncode == 0 and piped.stderr == "" and "counting" not in piped.stdout


def test_render_line_says_what_the_mesh_reader_dropped_or_replaced(tmp_path):
    """Faces dropped as degenerate and file normals recomputed are said on the render line, not only in
    --stats-json: a quad, two degenerate faces (a repeated vertex, zero area) and one zero-length normal."""
    obj = tmp_path / "degenerate.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 2 0\nvn 0 0 1\nvn 0 0 0\n"
                   "f 1//1 2//1 3//1\nf 2//1 4//2 3//1\nf 1//1 1//1 2//1\nf 1//1 4//1 5//1\n")
    r = run_cli("render", obj, "-o", tmp_path / "d.png", "--width", 32, "--height", 24)
    assert r.returncode == 0, r.stderr
    assert "2 triangles (2 degenerate faces skipped; 1 bad file normal recomputed)," in r.stdout, r.stdout
    clean = tmp_path / "clean.obj"
    clean.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    r = run_cli("render", clean, "-o", tmp_path / "c.png", "--width", 32, "--height", 24)
    assert r.returncode == 0 and "1 triangles, " in r.stdout and "skipped" not in r.stdout, r.stdout


@pytest.mark.parametrize("size", [(64, 48), (40, 64)])
def test_a_mesh_file_is_framed_whole_whatever_its_shape(tmp_path, size):
    """`shadelab render box.obj` frames the bounding sphere, so boxes long along x, y and z, in a wide and a
    tall image, cover no pixel of the image border (the camera at 0.9 r / tan(fov/2) cut a 1x2x0.5 box off
    at the top and bottom), yet fill it (the box spans at least a third of its narrower side: seen along
    its length, a 4x1x1 box is small within its bounding sphere)."""
    import numpy as np
    import trimesh

    calls = []
    for axis in range(3):
        extents = [1.0, 1.0, 1.0]
        extents[axis] = 4.0
        path = tmp_path / f"box-{'xyz'[axis]}.obj"
        trimesh.creation.box(extents=extents).export(path)
        calls.append(("render", path, "-o", path.with_suffix(".png"), "--width", size[0], "--height", size[1]))
    for call, r in zip(calls, run_many(*calls)):
        assert r.returncode == 0, r.stderr
        img = np.asarray(Image.open(call[3]).convert("RGB"))
        edge = np.concatenate([img[0], img[-1], img[:, 0], img[:, -1]])
        colours, counts = np.unique(edge, axis=0, return_counts=True)
        bg = colours[counts.argmax()]  # the background: most of the border, even where the mesh reaches it
        covered = (img != bg).any(axis=2)
        border = np.concatenate([covered[0], covered[-1], covered[:, 0], covered[:, -1]])
        assert not border.any(), f"{call[1].name} at {size}: {int(border.sum())} border pixels covered"
        ys, xs = np.nonzero(covered)
        span = max(xs.max() - xs.min() + 1, ys.max() - ys.min() + 1)
        assert span >= min(size) / 3, (call[1].name, size, span)


@pytest.mark.slow
def test_ctrl_c_in_the_first_compile_is_one_line_130_no_image_and_a_usable_cache(tmp_path):
    """`shadelab render examples/sphere.json -m slerp` with an empty kernel cache, SIGINT after a few
    seconds (at several points of numba's first compile): every time one line ("shadelab: interrupted",
    after the compile notice), exit 130, no image and nothing else in the output folder; then a run that is
    left alone succeeds from the cache so made, and the one after it compiles nothing. (Before: sometimes a
    75-line traceback ending "no compiled object yet for <Library '_renumber'>", exit 1; sometimes the
    interrupt was swallowed in a ctypes callback and the render ran on and wrote the image.)"""
    import signal
    import time

    sphere = Path(__file__).resolve().parents[1] / "examples" / "sphere.json"
    out = tmp_path / "out"
    out.mkdir()
    env = {**os.environ, "SHADELAB_CACHE_DIR": str(tmp_path / "cache")}
    args = [sys.executable, "-m", "shadelab", "render", str(sphere), "-m", "slerp", "-o", str(out / "s.png")]
    for delay in (3.0, 5.0, 6.0, 9.0, 12.0):
        proc = subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
        lines = [ln for ln in stderr.splitlines() if not ln.startswith("shadelab: compiling the kernels")]
        assert proc.returncode == 130 and lines == ["shadelab: interrupted"], (delay, proc.returncode, stderr)
        assert stdout == "" and not list(out.iterdir()), (delay, stdout, list(out.iterdir()))
    r = subprocess.run(args, env=env, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert [p.name for p in out.iterdir()] == ["s.png"]
    r = subprocess.run(args, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "compiling" not in r.stderr and "compilation" not in r.stdout, (r.stdout, r.stderr)
