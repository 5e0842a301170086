"""Shared fixtures. Makes `src/` importable when shadelab is not installed.

Some tests need things outside the repository: the shared meshes (`SHADELAB_MESHES`, default
`../shared/meshes`), Mesa's EGL (the OpenGL backend) and Chromium (page tests). Where one is missing they
skip with the reason, unless `SHADELAB_REQUIRE` names it (comma-separated: meshes, gl, chromium, or all):
then they fail, so a CI run that should have everything cannot pass by skipping. `.ci/run` sets it.
"""
from __future__ import annotations

import importlib.util
from contextlib import contextmanager
import os
import shutil
import sys
from pathlib import Path

import pytest

_SRC = Path(__file__).resolve().parents[1] / "src"
if importlib.util.find_spec("shadelab") is None and _SRC.is_dir():
    sys.path.insert(0, str(_SRC))

from shadelab.paths import meshes_dir  # noqa: E402

REQUIRED = {w.strip() for w in os.environ.get("SHADELAB_REQUIRE", "").split(",") if w.strip()}


def need(what: str, ok: bool, why: str) -> None:
    """Skip the test when `ok` is false, or fail it when SHADELAB_REQUIRE asks for `what`."""
    if ok:
        return
    if what in REQUIRED or "all" in REQUIRED:
        pytest.fail(f"{why} (SHADELAB_REQUIRE={os.environ.get('SHADELAB_REQUIRE')} says it must be here)")
    pytest.skip(why)


def one_line_error(r, *needles):
    """`r` failed the way bad input must: exit 2, one line on stderr naming what is wrong, no traceback."""
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shadelab: error: "), r.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


def mesh_path(rel: str) -> Path:
    """A file under the shared meshes (skips, or fails under SHADELAB_REQUIRE, when it is absent)."""
    p = meshes_dir() / rel
    need("meshes", p.is_file(), f"shared test mesh {p} not found (set SHADELAB_MESHES)")
    return p


def chromium() -> str:
    """The system Chromium's path (skips or fails as above when there is none)."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    need("chromium", exe is not None, "no chromium binary on PATH (Debian: apt-get install chromium)")
    return exe


def gl_status() -> tuple[bool, str]:
    from shadelab.backends.opengl import available

    return available()


@pytest.fixture(scope="session")
def shared_meshes() -> Path:
    """The project's test meshes ($SHADELAB_MESHES, default ../shared/meshes next to the repository)."""
    d = meshes_dir()
    need("meshes", d.is_dir(), f"shared test meshes not found at {d} (set SHADELAB_MESHES)")
    return d


@pytest.fixture(scope="session")
def gl():
    """The OpenGL backend's module, when a headless EGL context can be made."""
    ok, why = gl_status()
    need("gl", ok, why)
    from shadelab.backends import opengl

    return opengl


#: Asked of every table of a page in the browser: cells whose right edge passes their table's visible box
#: (the scrolling container's, where there is one), and containers that scroll sideways.
_OVERFLOW_JS = """() => {
  const bad = [];
  document.querySelectorAll('table').forEach((t, i) => {
    const box = t.closest('.scroll') || t.parentElement;
    const right = Math.min(box.getBoundingClientRect().right, document.documentElement.clientWidth);
    if (box.scrollWidth > box.clientWidth) bad.push(`table ${i}: scrolls (${box.scrollWidth} > ${box.clientWidth} px)`);
    t.querySelectorAll('th, td').forEach(c => {
      const r = c.getBoundingClientRect().right;
      if (r > right + 0.5 || c.scrollWidth > c.clientWidth + 1)
        bad.push(`table ${i}: cell "${c.textContent.trim().slice(0, 40)}" ends at ${r.toFixed(0)} > ${right.toFixed(0)} px`);
    });
  });
  if (document.documentElement.scrollWidth > document.documentElement.clientWidth) bad.push('the page scrolls sideways');
  return bad;
}"""


@contextmanager
def chromium_browser():
    """The system Chromium under Playwright (nothing is downloaded: `executable_path`), closed at the end;
    skips, or fails under SHADELAB_REQUIRE, when Chromium or the playwright package is missing."""
    exe = chromium()
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        need("chromium", False, "the playwright package is not installed (pip install -e '.[test]')")
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=exe, args=["--no-sandbox", "--disable-gpu",
                                                                "--disable-background-networking"])
        try:
            yield browser
        finally:
            browser.close()


def viewer_canvas(page) -> str:
    """The viewer's image (the page's or the notebook widget's) as a data URL."""
    return page.evaluate("document.querySelector('.shadelab-viewer .sl-view').toDataURL()")


def viewer_frames(page) -> int:
    """How many frames the viewer has drawn."""
    return int(page.evaluate("document.querySelector('.shadelab-viewer').dataset.frames"))


def drag_viewer(page, dy: int) -> int:
    """Drag across the viewer's image as a user orbits (five steps of 12 px right and `dy` down); returns
    the number of frames drawn before the drag."""
    box = page.locator(".sl-view").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    n = viewer_frames(page)
    page.mouse.move(x, y)
    page.mouse.down()
    for i in range(1, 6):
        page.mouse.move(x + 12 * i, y + dy * i)
        page.wait_for_timeout(30)
    page.mouse.up()
    return n


def table_overflow(page: Path, widths=(1280, 1920), shots: Path | None = None) -> dict[int, list[str]]:
    """{window width: [what overflows]} for the page opened in the system Chromium (Playwright) at each
    width; screenshots to `shots/<width>.png` when given."""
    out = {}
    with chromium_browser() as browser:
        for w in widths:
            pg = browser.new_page(viewport={"width": w, "height": 900})
            pg.goto(page.resolve().as_uri())
            out[w] = pg.evaluate(_OVERFLOW_JS)
            if shots is not None:
                pg.screenshot(path=str(shots / f"{w}.png"), full_page=True)
            pg.close()
    return out
