"""The kernel cache folder (issue 20, items 5 and 6): an unusable folder is one warning line, kernels compile in
memory and nothing is written into the package (numba's own fallback writes into its __pycache__); a
read-only folder that holds the kernels is used. Read-only is made real for root too: the subprocess runs
without CAP_DAC_OVERRIDE (setpriv), so the permission bits hold for it as for any user."""
from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

import shadelab

from conftest import need

PACKAGE = Path(shadelab.__file__).resolve().parent
SETPRIV = shutil.which("setpriv")


def unprivileged() -> list[str]:
    """The prefix that runs a command without the right to ignore permission bits (root keeps its uid)."""
    if os.geteuid() != 0:
        return []
    need("setpriv", SETPRIV is not None, "running as root without setpriv: a read-only folder cannot be made")
    caps = "-dac_override,-dac_read_search"
    return [SETPRIV, f"--bounding-set={caps}", f"--inh-caps={caps}"]


def run(args, cache, *, prefix=(), env=None, timeout=600):
    e = {**os.environ, "SHADELAB_CACHE_DIR": str(cache), **(env or {})}
    return subprocess.run([*prefix, sys.executable, *map(str, args)], capture_output=True, text=True, env=e,
                          timeout=timeout)


def numba_files() -> set[Path]:
    return set(PACKAGE.rglob("*.nbi")) | set(PACKAGE.rglob("*.nbc"))


def read_only(root: Path) -> None:
    for p in [root, *root.rglob("*")]:
        p.chmod(p.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))


# a few small kernels (the draw order's), compiled in seconds: enough to see where numba writes its cache
DRAW = ("-c", "import shadelab, shadelab._jit as j; from shadelab.mesh.order import draw_mesh; "
              "draw_mesh(shadelab.load_mesh(shadelab.scene.default_scene().mesh)); print(j.CACHE.mode)")


def test_a_cache_folder_that_is_a_file_compiles_in_memory_and_writes_nothing(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("")
    before = numba_files()
    r = run(DRAW, afile)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["memory"]
    assert f"CacheWarning: kernel cache folder {afile}: is a file, not a folder: compiling in memory" in r.stderr
    assert numba_files() == before  # numba's fallback would have put the kernels into the package
    assert afile.read_text() == ""


def test_an_unwritable_empty_folder_compiles_in_memory_and_writes_nothing(tmp_path):
    prefix = unprivileged()
    ro = tmp_path / "ro"
    ro.mkdir()
    read_only(ro)
    before = numba_files()
    r = run(DRAW, ro, prefix=prefix)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["memory"], r.stderr
    assert f"kernel cache folder {ro}: cannot be written (Permission denied): compiling in memory" in r.stderr
    assert numba_files() == before and list(ro.iterdir()) == []


def test_the_command_says_once_why_and_its_compile_notice_is_true(tmp_path):
    """`shadelab render` with an unusable cache: the warning line, then a notice that says the kernels are
    compiled for this run only (the old one promised "cached afterwards" and the next run loaded them from
    the package's __pycache__). Stopped after the notice: the compile itself is what the tests above show."""
    afile = tmp_path / "afile"
    afile.write_text("")
    proc = subprocess.Popen([sys.executable, "-m", "shadelab", "render", "-o", tmp_path / "x.png"],
                            stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "SHADELAB_CACHE_DIR": str(afile)})
    try:
        lines = [proc.stderr.readline(), proc.stderr.readline()]
    finally:
        proc.kill()
        proc.communicate()
    assert lines[0].strip() == (f"shadelab: warning: kernel cache folder {afile}: is a file, not a folder: "
                                f"compiling in memory for this run, nothing is cached (point "
                                f"SHADELAB_CACHE_DIR at a writable folder)"), lines
    assert lines[1].startswith("shadelab: compiling the kernels for phong") and \
        "compiled in memory for this run only" in lines[1] and "cached afterwards" not in lines[1], lines
    r = run(["-m", "shadelab", "compile", "-m", "phong"], afile)
    assert r.returncode == 2 and r.stderr.strip().splitlines()[-1] == (
        f"shadelab: error: compile: the kernel cache folder {afile} is a file, not a folder: nothing compiled "
        f"now could be kept (point SHADELAB_CACHE_DIR at a writable folder)"), r.stderr


def test_a_read_only_cache_that_holds_the_kernels_is_used(tmp_path):
    """A warm cache copied and made read-only (as baked into an image or mounted read-only): `shadelab
    render` loads every kernel from it (numba's cache log: loaded, never saved), says nothing about
    compiling, writes nothing into it or into the package."""
    import shadelab._jit as jit

    prefix = unprivileged()
    shadelab.render(shadelab.scene.default_scene().with_image_size(16, 16), "phong")  # warm (or make warm)
    root = tmp_path / "baked"
    shutil.copytree(jit.CACHE.folder, root / Path(jit.CACHE.folder).name)
    read_only(root)
    listing = sorted((str(p), p.stat().st_mtime_ns) for p in root.rglob("*"))
    before = numba_files()
    r = run(["-m", "shadelab", "render", "--width", 32, "--height", 32, "-o", tmp_path / "x.png"], root,
            prefix=prefix, env={"NUMBA_DEBUG_CACHE": "1"})
    assert r.returncode == 0, r.stderr
    log = [ln for ln in r.stdout.splitlines() if ln.startswith("[cache]")]
    assert any("data loaded from" in ln for ln in log), r.stdout
    assert not [ln for ln in log if "saved" in ln], log  # nothing compiled again
    assert "compiling" not in r.stderr and "warning" not in r.stderr, r.stderr
    assert "(including the kernels' compilation)" not in r.stdout
    assert sorted((str(p), p.stat().st_mtime_ns) for p in root.rglob("*")) == listing
    assert numba_files() == before


def test_compile_says_loaded_when_every_method_came_from_the_cache():
    """`shadelab compile` said "compiled 8 methods in 4.0 s" when every one came from the cache."""
    shadelab.render(shadelab.scene.default_scene().with_image_size(16, 16), "flat")  # compiled and marked
    r = subprocess.run([sys.executable, "-m", "shadelab", "compile", "-m", "flat", "-j", "1"], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert lines[0].startswith("flat: ") and lines[0].endswith(" s (loaded from the cache)"), lines
    assert lines[-1].startswith("loaded 1 method from the kernel cache in "), lines
    assert "compiled" not in r.stdout, r.stdout


def test_compile_line_counts_what_was_compiled_and_what_loaded():
    from shadelab.cli.compile import done_line

    assert done_line(3, 0) == "compiled 3 methods" and done_line(0, 1) == "loaded 1 method from the kernel cache"
    assert done_line(1, 7) == "compiled 1 method and loaded 7 from the kernel cache"
