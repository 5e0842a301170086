"""Every `shadelab ...` command in the ``` blocks of the README and of docs/reference.md (where the README's
reference material went, issue 30) runs as written and exits 0 (issue 20, item 4), at small sizes: options
that only shrink the work are appended (a later option wins), nothing else changes.
The commands run in a scratch folder laid out like the checkout (`examples/`, `../shared`), so their
outputs land there; `view` runs until it serves its page and is then stopped with Ctrl-C."""
from __future__ import annotations

import os
import re
import shlex
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import need

ROOT = Path(__file__).resolve().parents[1]
#: the pages whose commands run here: the README, and the reference its details moved to
PAGES = (ROOT / "README.md", ROOT / "docs" / "reference.md")
#: the README's two commands, exactly as .ci/run runs the second
INSTALL, TEST = "pip install -e . && shadelab render", "pip install -e '.[test,gl]' && pytest"

#: lines that need a running Dask cluster (or a machine named HOST): not run here, with the reason
CLUSTER = ("dask scheduler", "dask worker", "--scheduler tcp://HOST")

#: per command: what is appended so that it runs in seconds (the same code paths, small sizes)
SMALL = {
    "render": ["--width", "48", "--height", "48"],
    "compare": ["--width", "40", "--height", "40", "--no-ops", "--frames", "2"],
    "animate": ["--width", "32", "--height", "32", "--frames", "2"],
    "view": ["--no-browser", "--port", "0"],
    "sweep": ["--sizes", "32", "--views", "1", "--workers", "1"],
    "ops": ["--no-measure"],
    "bench": ["--rounds", "1"],
}
#: commands that take more than ~15 s warm on 2 cores (a Dask cluster, the benchmark, many kernels)
SLOW = ("shadelab sweep", "shadelab bench", "--repeat 5", "shadelab ops -m")


def readme_commands(pages=PAGES) -> list[str]:
    """Each `shadelab ...` command of the pages' fenced blocks (continuations joined, comments cut, the
    `shadelab` part of `a && shadelab b`), in order."""
    text = "\n".join(p.read_text() for p in pages)
    out = []
    for block in re.findall(r"^```[^\n]*\n(.*?)^```", text, flags=re.S | re.M):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.split("  #")[0].split(" # ")[0].strip()
            for part in line.split("&&"):
                part = part.strip()
                if part.startswith("shadelab ") or part == "shadelab":
                    out.append(" ".join(part.split()))
    return list(dict.fromkeys(out))  # a command both pages show runs once


COMMANDS = readme_commands()


def test_the_readme_has_the_commands_it_documents():
    """The extraction itself: every section's examples are found (a broken pattern would run nothing)."""
    assert len(COMMANDS) >= 20, COMMANDS
    readme = readme_commands(PAGES[:1])
    for needle in ("shadelab render examples/bunny.json", "shadelab compare examples/spot.json",
                   "shadelab animate examples/spot.json --motion camera", "shadelab sweep ../shared/meshes",
                   "shadelab view examples/bunny.json", "shadelab ops --paper",
                   "shadelab sweep-report results.parquet"):
        assert any(c.startswith(needle) for c in readme), needle  # the README shows each section's command
    for needle in ("shadelab bench --quick", "shadelab render examples/armadillo.json", "shadelab scene --default",
                   "shadelab ops -m phong-scalar", "shadelab sweep ../shared/meshes/cube"):
        assert any(c.startswith(needle) for c in COMMANDS), needle  # ... and the reference the rest


def test_the_readme_opens_with_the_two_commands_ci_runs():
    """The first screen's two commands, exactly; .ci/run runs the second as written."""
    text = (ROOT / "README.md").read_text()
    head = text.split("\n## ", 2)
    assert head[1].startswith("Two commands") and f"```\n{INSTALL}\n```" in head[1] and \
        f"```\n{TEST}\n```" in head[1], head[1][:400]
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines() if line.strip()]
    assert ci[-1] == TEST


@pytest.fixture(scope="module")
def checkout(tmp_path_factory):
    """A scratch folder laid out like the checkout: `examples` and `../shared` resolve as in the repo."""
    base = tmp_path_factory.mktemp("readme")
    need("meshes", (ROOT.parent / "shared" / "meshes").is_dir(), "../shared/meshes not found")
    (base / "shared").symlink_to(ROOT.parent / "shared")
    (base / "repo").mkdir()
    (base / "repo" / "examples").symlink_to(ROOT / "examples")
    return base / "repo"


def _argv(command: str) -> tuple[list[str], str | None]:
    """The command's arguments with the small sizes appended, and a file its stdout goes to (`> file`)."""
    command, _, redirect = command.partition(" > ")
    argv = shlex.split(command)[1:]
    if argv and argv[0] == "compare" and "--animate" not in argv:
        argv += SMALL["compare"][:-2]  # --frames only goes with --animate
    elif argv and argv[0] == "ops" and "--paper" not in argv:
        pass  # --no-measure only goes with --paper
    elif argv and argv[0] in SMALL:
        argv += SMALL[argv[0]]
    return argv, redirect.strip() or None


def _params():
    for c in COMMANDS:
        marks = []
        if any(x in c for x in CLUSTER):
            marks.append(pytest.mark.skip(reason="needs a running Dask cluster"))
        if any(x in c for x in SLOW):
            marks.append(pytest.mark.slow)
        yield pytest.param(c, marks=marks, id=c[:70])


@pytest.mark.parametrize("command", list(_params()))
def test_readme_command_runs(command, checkout):
    argv, redirect = _argv(command)
    # the sweep-report and --resume lines read what the first sweep wrote
    if argv[0] == "sweep-report" or "--resume" in argv:
        first = next(c for c in COMMANDS if c.startswith("shadelab sweep ") and "--resume" not in c)
        if not (checkout / "results.parquet").exists():
            r = subprocess.run([sys.executable, "-m", "shadelab", *_argv(first)[0]], cwd=checkout,
                               capture_output=True, text=True, timeout=600)
            assert r.returncode == 0, r.stderr
    env = {**os.environ, "BROWSER": "true"}  # `--open` opens "a browser" that does nothing
    full = [sys.executable, "-m", "shadelab", *argv]
    if argv[0] == "view":
        proc = subprocess.Popen(full, cwd=checkout, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                env=env)
        try:
            line = proc.stdout.readline()
        finally:
            proc.send_signal(signal.SIGINT)
            _, err = proc.communicate(timeout=120)
        assert "at http://127.0.0.1:" in line, line + err
        assert proc.returncode in (0, 130) and "Traceback" not in err, err
        return
    r = subprocess.run(full, cwd=checkout, capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, (command, argv, r.stdout[-2000:], r.stderr[-2000:])
    assert "Traceback" not in r.stderr, r.stderr
    if redirect:
        (checkout / redirect).write_text(r.stdout)
        assert r.stdout.strip()
