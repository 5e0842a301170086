"""Layers that point one way: no import cycle between the modules of one package (lazy imports inside
functions included), and no module importing another module's private names."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "src" / "shadelab"


def _module(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path):
    """(imported module, names) for every import statement of the file, relative ones resolved."""
    mod = _module(path)
    package = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            yield target, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, []


FILES = sorted(PKG.rglob("*.py"))
MODULES = {_module(f) for f in FILES}


def _graph() -> dict[str, set[str]]:
    """module -> the modules of the same package it imports (a name imported from a package that is a
    submodule counts as that submodule)."""
    g: dict[str, set[str]] = {}
    for f in FILES:
        mod = _module(f)
        pkg = mod if f.name == "__init__.py" else mod.rsplit(".", 1)[0]
        deps = g.setdefault(mod, set())
        for target, names in _imports(f):
            for t in [target] + [f"{target}.{n}" for n in names]:
                if t in MODULES and t != mod and t.rsplit(".", 1)[0] == pkg and t != pkg:
                    deps.add(t)
    return g


def _cycles(g: dict[str, set[str]]) -> list[list[str]]:
    found, state = [], {}

    def visit(n, stack):
        state[n] = 1
        stack.append(n)
        for m in sorted(g.get(n, ())):
            if state.get(m) == 1:
                found.append(stack[stack.index(m):] + [m])
            elif m not in state:
                visit(m, stack)
        stack.pop()
        state[n] = 2

    for n in sorted(g):
        if n not in state:
            visit(n, [])
    return found


def test_no_import_cycle_inside_a_package():
    cycles = _cycles(_graph())
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_the_cycle_check_finds_a_cycle():
    assert _cycles({"a.x": {"a.y"}, "a.y": {"a.x"}}) == [["a.x", "a.y", "a.x"]]


# private names that one module of the package may take from another: (module, name) -> why
ALLOWED_PRIVATE: dict[tuple[str, str], str] = {}


def test_no_module_imports_another_modules_private_names():
    bad = []
    for f in FILES:
        mod = _module(f)
        for target, names in _imports(f):
            if not target.startswith("shadelab") or target == mod:
                continue
            for n in names:
                if n.startswith("_") and not n.startswith("__") and f"{target}.{n}" not in MODULES \
                        and (target, n) not in ALLOWED_PRIVATE:  # a private module of the package is its own
                    bad.append(f"{mod} imports {target}.{n}")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("where", ["tests", "benchmarks", "tools"])
def test_tests_and_scripts_use_public_names(where):
    bad = []
    for f in sorted((PKG.parents[1] / where).rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("shadelab"):
                bad += [f"{f.name}: {node.module}.{a.name}" for a in node.names
                        if a.name.startswith("_") and not a.name.startswith("__")]
    assert not bad, "\n".join(bad)
