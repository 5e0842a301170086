"""What a sweep will run: the meshes its arguments name, its sizes and views, and one `Task` per
mesh x view x size (less what an earlier run of the same output already holds).

Everything here is checked before a cluster starts, so bad arguments cost nothing and say what is wrong
in one line (`ShadelabError`).
"""
from __future__ import annotations

import glob
from dataclasses import dataclass
from pathlib import Path

from ..errors import ShadelabError
from ..scene.values import MESH_EXTENSIONS

#: Views a sweep may ask for (the directions are a Fibonacci lattice of this many points).
MAX_VIEWS = 10_000


@dataclass(frozen=True)
class Task:
    """One unit of work for a worker: one mesh seen from one direction at one size, with every method
    that still has no row (the reference is always rendered, to compare against)."""

    mesh: str                              # absolute path (workers may run in another folder), or primitive:...
    views: int
    view: int
    direction: tuple[float, float, float]  # from the bounding box's centre towards the eye
    size: int
    methods: tuple[str, ...]               # canonical specs
    reference: str

    def key(self, method: str) -> tuple:
        """The row key (schema.KEY) of this task's row for `method`."""
        return (self.mesh, self.views, self.view, self.size, self.reference, method)


def is_mesh_file(p: Path) -> bool:
    return p.is_file() and p.suffix.lower() in MESH_EXTENSIONS


#: A sweep argument naming a built-in primitive: `primitive:torus,segments=96` (the scene file's keys).
PRIMITIVE = "primitive:"


def parse_primitive(arg: str) -> tuple[str, dict]:
    """(name, params) of a `primitive:NAME[,key=value,...]` argument, checked as a scene file's mesh is;
    the values are numbers. ShadelabError naming the argument otherwise."""
    from ..scene.values import primitive_params

    name, *items = arg[len(PRIMITIVE):].split(",")
    params: dict = {}
    for item in items:
        key, eq, val = item.partition("=")
        try:
            params[key.strip()] = float(val) if "." in val or "e" in val.lower() else int(val)
        except ValueError:
            raise ShadelabError(f"{arg}: expected key=number, got {item!r}") from None
        if not eq:
            raise ShadelabError(f"{arg}: expected key=number, got {item!r}")
    try:
        return name.strip(), primitive_params(name.strip(), params, key=arg)
    except ShadelabError as exc:
        raise ShadelabError(str(exc)) from None


def find_meshes(args) -> list[Path]:
    """Mesh files named by `args`: files (taken as they are, whatever their extension: a file that does
    not load becomes an error row), folders (every mesh file below them, recursively) and glob patterns
    (`**` recursive). Absolute, resolved, without repeats, sorted. An argument that names nothing, or a
    folder that holds no mesh file, is a ShadelabError. `primitive:NAME[,key=value,...]` names a built-in
    primitive (sphere, torus, teapot: the analytic ones are what `--reference truth` needs), kept as written."""
    found: set[Path] = set()
    if isinstance(args, (str, Path)):
        args = [args]
    args = [str(a) for a in args]
    if not args:
        raise ShadelabError("no meshes given: name mesh files, folders or glob patterns")
    exts = ", ".join(MESH_EXTENSIONS)
    for arg in args:
        p = Path(arg).expanduser()
        if arg.startswith(PRIMITIVE):
            parse_primitive(arg)
            found.add(Path(arg))
        elif p.is_dir():
            inside = [q for q in p.rglob("*") if is_mesh_file(q)]
            if not inside:
                raise ShadelabError(f"no meshes found: folder {arg} holds no mesh file ({exts})")
            found.update(q.resolve() for q in inside)
        elif p.is_file():
            found.add(p.resolve())
        elif glob.has_magic(arg):
            matched = [Path(m) for m in glob.glob(str(p), recursive=True)]
            files = [m for m in matched if is_mesh_file(m)]
            for d in (m for m in matched if m.is_dir()):
                files += [q for q in d.rglob("*") if is_mesh_file(q)]
            if not files:
                raise ShadelabError(f"no meshes found: pattern {arg!r} matches no mesh file ({exts})")
            found.update(q.resolve() for q in files)
        else:
            raise ShadelabError(f"no meshes found: {arg}: no such file, folder or pattern")
    return sorted(found)


def parse_sizes(text) -> list[int]:
    """'256,512' (or a list of ints) -> [256, 512]: square image sides, each checked as a scene's image
    size is; repeats dropped, order kept."""
    from ..scene.values import check_image_size

    items = [t.strip() for t in text.split(",")] if isinstance(text, str) else list(text)
    out: list[int] = []
    for t in items:
        if t == "":
            continue
        try:
            s = int(t)
        except (TypeError, ValueError):
            raise ShadelabError(f"--sizes: {t!r} is not an integer (expected e.g. 256,512)") from None
        if s < 1:
            raise ShadelabError(f"--sizes: sizes must be positive, got {s}")
        try:
            check_image_size(s, s)
        except ShadelabError as e:
            raise ShadelabError(f"--sizes: {s}: {e}") from None
        if s not in out:
            out.append(s)
    if not out:
        raise ShadelabError(f"--sizes: no size given in {text!r} (expected e.g. 256,512)")
    return out


def parse_specs(methods, reference: str) -> tuple[list[str], str]:
    """Canonical spec strings of a method list (`split_methods`'s grammar, or a list) and the reference;
    unknown names or parameters are MethodSpecErrors, repeats are dropped."""
    from ..spans.registry import parse_method, split_methods

    specs: list[str] = []
    for s in split_methods(methods):
        c = str(parse_method(s))
        if c not in specs:
            specs.append(c)
    if not specs:
        raise ShadelabError("--methods: no method given")
    return specs, str(parse_method(reference))


def check_views(views: int) -> int:
    if isinstance(views, bool) or not isinstance(views, int) or not 1 <= views <= MAX_VIEWS:
        raise ShadelabError(f"--views: must be an integer in 1..{MAX_VIEWS}, got {views!r}")
    return views


def file_size(path) -> int:
    try:
        return Path(path).stat().st_size
    except OSError:
        return 0


def make_tasks(meshes: list[Path], sizes: list[int], views: int, methods: list[str], reference: str,
               done: set | frozenset = frozenset()) -> tuple[list[Task], int]:
    """(tasks still to run, tasks skipped because every row of theirs is in `done`, a set of row keys).
    A task some of whose rows are done runs only the missing methods. The largest mesh files come first:
    long tasks started early leave short ones to fill the end, so no worker waits long for the last."""
    from ..scene.framing import sphere_directions

    dirs = [tuple(float(x) for x in d) for d in sphere_directions(views)]
    tasks: list[Task] = []
    skipped = 0
    for mesh in sorted(meshes, key=lambda p: (-file_size(p), str(p))):
        for size in sizes:
            for v, d in enumerate(dirs):
                t = Task(str(mesh), views, v, d, size, tuple(methods), reference)
                todo = tuple(m for m in methods if t.key(m) not in done)
                if not todo:
                    skipped += 1
                    continue
                tasks.append(t if todo == t.methods else Task(t.mesh, views, v, d, size, todo, reference))
    return tasks, skipped
