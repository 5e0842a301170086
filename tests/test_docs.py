"""The docs cannot drift from the code: every name of the package that README.md and docs/*.md cite in
backticks (`shadelab.x.y`, `module.function`, `package/module.py`) must still exist.

A rename that forgets the docs fails here, with the file, the line and the name.
"""
from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import pkgutil
import re
from pathlib import Path

import pytest

import shadelab

REPO = Path(__file__).resolve().parents[1]
PKG = REPO / "src" / "shadelab"
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]

# every module of the package, by dotted name, and by its last component (`binary` -> shadelab.spans.binary)
MODULES = sorted(m.name for m in pkgutil.walk_packages(shadelab.__path__, "shadelab."))
BY_BASENAME: dict[str, list[str]] = {}
for _m in ["shadelab", *MODULES]:
    BY_BASENAME.setdefault(_m.rsplit(".", 1)[-1], []).append(_m)
TOP = {p.name for p in PKG.iterdir() if p.is_dir() and (p / "__init__.py").exists()} | \
      {p.stem for p in PKG.glob("*.py")}

CODE = re.compile(r"`([^`\n]+)`")
DOTTED = re.compile(r"(?<![\w./-])(_?[A-Za-z][\w]*(?:\.[A-Za-z_]\w*)+)(?:\(\))?")
PYPATH = re.compile(r"(?<![\w./-])((?:[\w-]+/)+[\w-]+\.py)(?:::\w+)?")
FILE_SUFFIXES = {"json", "html", "npz", "png", "obj", "ply", "stl", "off", "md", "txt", "toml", "csv", "gz",
                 "mp4", "gif", "svg", "webm", "py", "jpg", "yaml", "yml", "js", "css", "so"}


def _cited(name: str) -> bool:
    """A dotted name that means the package: `shadelab.…`, or headed by one of its modules or of the names
    it exports (`Frame.redraw`), and not a file name (`report.html`)."""
    if name.rsplit(".", 1)[-1] in FILE_SUFFIXES:
        return False
    head = name.split(".", 1)[0]
    return head == "shadelab" or head in TOP or head in BY_BASENAME or head in shadelab.__all__


def _citations():
    for doc in DOCS:
        fenced = False
        for lineno, line in enumerate(doc.read_text().splitlines(), 1):
            if line.lstrip().startswith("```"):
                fenced = not fenced
                continue
            if fenced:  # examples: variables may shadow module names (`frame.color`), so only `shadelab.…`
                for m in DOTTED.finditer(line):
                    if m.group(1).startswith("shadelab."):
                        yield doc, lineno, "name", m.group(1)
                continue
            for span in CODE.findall(line):
                for m in DOTTED.finditer(span):
                    if _cited(m.group(1)):
                        yield doc, lineno, "name", m.group(1)
                for m in PYPATH.finditer(span):
                    path = m.group(1)
                    head = path.split("/", 1)[0]
                    if head in {"shadelab", "src", "tests", "tools", "benchmarks", "examples"} or head in TOP:
                        yield doc, lineno, "path", path


def _has(obj, attr: str) -> bool:
    """getattr, and also the fields of dataclasses and NamedTuples (which a class may not carry as
    attributes when they have no default)."""
    if hasattr(obj, attr):
        return True
    if dataclasses.is_dataclass(obj) and attr in {f.name for f in dataclasses.fields(obj)}:
        return True
    return attr in getattr(obj, "__annotations__", {})


def _field_type(cls: type, name: str):
    """The class a field's annotation names (`stats: FrameStats | None` -> FrameStats), from its module."""
    import sys

    mod = sys.modules[cls.__module__]
    for ident in re.findall(r"[A-Za-z_]\w*", str(cls.__annotations__[name])):
        t = getattr(mod, ident, None)
        if isinstance(t, type) and t.__module__.startswith("shadelab"):
            return t
    return None


def _resolve_from(module: str, rest: list[str]) -> bool:
    try:
        obj = importlib.import_module(module)
    except ImportError:
        return False
    for i, part in enumerate(rest):
        lazy = getattr(obj, "_LAZY", {}).get(part)  # shadelab's lazy names: one may need an extra not installed
        if lazy is not None and i == len(rest) - 1:
            return importlib.util.find_spec(f"{obj.__name__}.{lazy[0]}") is not None
        if _has(obj, part):
            nxt = getattr(obj, part, None)
            if isinstance(obj, type) and part in getattr(obj, "__annotations__", {}):
                nxt = _field_type(obj, part) or nxt  # a field: follow its declared type (`Frame.stats.…`)
            obj = nxt
            if obj is None and i < len(rest) - 1:
                return False
            continue
        try:  # a submodule not imported by its package
            obj = importlib.import_module(f"{obj.__name__}.{part}")
        except (ImportError, AttributeError):
            return False
    return True


def resolves(name: str) -> bool:
    """`name` is a dotted path into shadelab: from the package (`shadelab.a.b`, `a.b` with `a` a top-level
    module or subpackage) or from any module whose last component is its head (`binary.soa_counts`)."""
    parts = name.split(".")
    if parts[0] == "shadelab":
        return _resolve_from("shadelab", parts[1:])
    if parts[0] in shadelab.__all__ and _resolve_from("shadelab", parts):
        return True
    starts = []
    if parts[0] in TOP:
        starts.append(f"shadelab.{parts[0]}")
    starts += BY_BASENAME.get(parts[0], [])
    return any(_resolve_from(s, parts[1:]) for s in dict.fromkeys(starts))


def scene_key(name: str) -> bool:
    """`name` is a key path of a scene file (`camera.target`), which SCENE.md's keys share with module names."""
    d = shadelab.default_scene().to_dict()
    for part in name.split("."):
        if not isinstance(d, dict) or part not in d:
            return False
        d = d[part]
    return True


def path_exists(path: str) -> bool:
    """`path` names a file of the repository: from its root, from src/, or from src/shadelab/."""
    return any((base / path).is_file() for base in (REPO, REPO / "src", PKG))


CITED = sorted(set(_citations()), key=lambda c: (str(c[0]), c[1], c[3]))


def test_the_docs_cite_names_of_the_package():
    # the scan finds what it is meant to find, so a broken pattern cannot pass by citing nothing
    kinds = {(c[0].name, c[2]) for c in CITED}
    assert ("README.md", "name") in kinds and ("ops.md", "name") in kinds and ("design.md", "path") in kinds
    assert len(CITED) > 50


def test_every_cited_name_and_file_exists():
    missing = [f"{doc.relative_to(REPO)}:{line}: {what} `{name}`" for doc, line, what, name in CITED
               if not (resolves(name) or scene_key(name) if what == "name" else path_exists(name))]
    assert not missing, "the docs cite names the code no longer has:\n" + "\n".join(missing)


@pytest.mark.parametrize("name, ok", [
    ("shadelab.ops.count_ops", True), ("ops.counter.count_many", True), ("binary.soa_counts", True),
    ("shadelab.ops.no_such_thing", False), ("raster.kernel.render_bands", False),
    ("spans.dispatch.fill_span", False), ("_jit.current_stage", False), ("Frame.no_such_field", False),
    ("FrameStats.thread_seconds", True), ("Frame.stats.thread_seconds", True), ("Frame.stats.no_such", False),
])
def test_the_resolver_tells_present_from_stale(name, ok):
    assert resolves(name) is ok


def test_scene_key_paths_are_not_module_names():
    assert scene_key("camera.target") and scene_key("material.shininess")
    assert not scene_key("camera.look_at") and not resolves("camera.target")


def test_the_path_check_tells_present_from_stale():
    assert path_exists("spans/binary_soa.py") and path_exists("tests/test_ops.py")
    assert not path_exists("raster/kernel.py")


def test_design_notes_name_the_machine_of_every_stored_result():
    import json

    head = (REPO / "docs" / "design.md").read_text().split("\n## ", 1)[0]
    cpus = {}
    for f in (REPO / "benchmarks" / "results").glob("*.json"):
        d = json.loads(f.read_text())
        cpu = (d.get("machine") or {}).get("llvm_cpu") if isinstance(d.get("machine"), dict) else \
            (d.get("meta") or {}).get("cpu")  # bench and sweep results; the k=auto study's meta
        if cpu:
            cpus.setdefault(cpu, []).append(f.name)
    assert "rocketlake" in cpus
    for cpu, files in cpus.items():
        assert f"`{cpu}`" in head, f"docs/design.md's opening does not name {cpu}, the machine of {files}"


def test_readme_figures_are_the_stored_results_of_their_own_commands():
    """Each figure the README quotes from a run of its own commands (Gouraud's pops on the teapot, spot's
    binary:k=2 errors) is the one `python tools/readme_figures.py` stored in
    benchmarks/results/readme_figures.json, written as that file says, beside its command. (The README had
    said 5977 pops where its command gives 5978, and "5° and 7 levels" where it gives 5.15° and 11.)"""
    import json

    stored = json.loads((REPO / "benchmarks" / "results" / "readme_figures.json").read_text())
    # the README's reference material (with these figures) is docs/reference.md, which it links
    readme = " ".join(((REPO / "README.md").read_text() + (REPO / "docs" / "reference.md").read_text()).split())
    assert stored["figures"]
    for f in stored["figures"]:
        assert f["text"], f"readme_figures.json: {f['what']} has no text the README could say ({f['value']})"
        assert f["text"] in readme, f"README.md/docs/reference.md do not say {f['text']!r} ({f['what']}: {f['value']})"
        assert f["command"] in readme, f"README.md/docs/reference.md do not name the command of {f['what']}: {f['command']}"
    assert "readme_figures.json" in readme


def test_the_first_render_time_comes_from_its_results_file():
    """The first render's compile time is benchmarks/results/cold_start.json's (a fresh-clone run) once that
    file exists, quoted as its `readme_text` says; until then the README gives no number for it (it said
    "26 s" where 46.6 s quiet and 72 s under load were measured)."""
    import json

    readme = " ".join((REPO / "README.md").read_text().split())
    i = readme.index("The first time takes longer while the numba kernels compile")
    sentence = readme[i:readme.index(")", i) + 1]
    cold = REPO / "benchmarks" / "results" / "cold_start.json"
    if cold.exists():
        text = json.loads(cold.read_text())["readme_text"]
        assert text in sentence, f"README.md's first-render sentence does not say {text!r}: {sentence}"
    else:
        assert not re.search(r"\d\s*s for the default", sentence), sentence


def test_methods_md_teapot_temporal_rows_are_the_stored_run():
    """docs/methods.md's default-teapot rows of the temporal table (the same command as the README's) are
    readme_figures.json's `animate_teapot`: pops and max exactly, mean and p99 as rounded there."""
    import json

    stored = json.loads((REPO / "benchmarks" / "results" / "readme_figures.json").read_text())["animate_teapot"]
    rows = re.findall(r"^\| default teapot \| `([^`]+)` \| ([\d.]+) \| ([\d.]+) \| (\d+) \| (\d+) \|",
                      (REPO / "docs" / "methods.md").read_text(), flags=re.M)
    assert len(rows) == 4, rows
    for method, mean, p99, tmax, pops in rows:
        m = stored[method]
        assert (int(pops), int(tmax)) == (m["pops"], m["temporal_max"]), (method, pops, tmax, m)
        digits = len(mean.split(".")[1]) if "." in mean else 0
        assert abs(float(mean) - m["temporal_mean"]) <= 0.5 * 10 ** -digits + 1e-12, (method, mean, m)
        assert float(p99) == m["temporal_p99"], (method, p99, m)
