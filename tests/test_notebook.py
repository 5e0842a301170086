"""The tutorial notebook (examples/tour.ipynb) executed top to bottom with nbclient, and the widget in a real
JupyterLab opened by headless Chromium (Playwright, the system browser)."""
from __future__ import annotations

import json
import os
import re
import secrets
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import nbformat
import pytest

from conftest import chromium_browser, drag_viewer, mesh_path, need, viewer_canvas

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
TOUR = EXAMPLES / "tour.ipynb"
WIDGET_MIME = "application/vnd.jupyter.widget-view+json"


def _tour():
    nb = nbformat.read(TOUR, as_version=4)
    nbformat.validate(nb)
    return nb


def test_tour_is_committed_without_outputs():
    nb = _tour()
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(not c.outputs and c.execution_count is None for c in code)
    tags = [t for c in code for t in c.metadata.get("tags", [])]
    assert tags.count("setup") == 1 and tags.count("widget") == 1  # the cells the browser test runs


def test_tour_runs_top_to_bottom():
    """Every cell runs without an error (nbclient raises CellExecutionError naming the cell)."""
    from nbclient import NotebookClient

    mesh_path("spot/spot_triangulated.obj")  # the tour's scene draws the shared spot mesh
    nb = _tour()
    NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(EXAMPLES)}},
                   allow_errors=False).execute()
    outputs = {i: c.outputs for i, c in enumerate(nb.cells) if c.cell_type == "code"}
    assert all(o.output_type != "error" for out in outputs.values() for o in out)
    text = "".join(o.get("text", "") for out in outputs.values() for o in out if o.output_type == "stream")
    assert "spot_triangulated.obj 5856 triangles" in text and "pops" in text and "binary:k=3" in text
    data = [o.get("data", {}) for out in outputs.values() for o in out]
    assert sum("image/png" in d for d in data) >= 3  # frames and the error maps, shown inline
    assert any(WIDGET_MIME in d for d in data)        # the widget was displayed


# --------------------------------------------------------------------------- JupyterLab in Chromium


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _children(pid: int) -> list[int]:
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                if int((p / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    out.append(int(p.name))
            except (OSError, IndexError, ValueError):
                pass
    return out


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """JupyterLab on a free loopback port with a token, serving a notebook of the tour's setup and widget
    cells; stopped (with its kernels) at the end."""
    mesh_path("spot/spot_triangulated.obj")
    root = tmp_path_factory.mktemp("lab")
    tour = _tour()
    nb = nbformat.v4.new_notebook(metadata=tour.metadata)
    nb.cells = [nbformat.v4.new_code_cell(f"import os\nos.chdir({str(EXAMPLES)!r})")]
    nb.cells += [c for c in tour.cells if {"setup", "widget"} & set(c.metadata.get("tags", []))]
    nb.cells.append(nbformat.v4.new_code_cell('print("traits:", w.method, round(w.azimuth, 1))'))
    nbformat.write(nb, root / "widget.ipynb")
    # the README's widget block as a user pastes it, one line a cell, for Run All
    readme = nbformat.v4.new_notebook(metadata=tour.metadata)
    readme.cells = [nbformat.v4.new_code_cell(f"import os\nos.chdir({str(EXAMPLES.parent)!r})\nimport shadelab"),
                    nbformat.v4.new_code_cell('w = shadelab.widget("examples/bunny.json", '
                                              'methods=["phong", "gouraud", "binary"], size=256)'),
                    nbformat.v4.new_code_cell("w"),
                    nbformat.v4.new_code_cell('w.method = "binary:k=3"; w.azimuth = 40; w.width = 512')]
    nbformat.write(readme, root / "readme.ipynb")
    port, token = _free_port(), secrets.token_hex(16)
    env = {**os.environ, "JUPYTER_CONFIG_DIR": str(root / "config"), "JUPYTER_RUNTIME_DIR": str(root / "rt"),
           "JUPYTERLAB_WORKSPACES_DIR": str(root / "workspaces")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "jupyterlab", "--no-browser", "--ip=127.0.0.1", f"--port={port}",
         "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={root}",
         "--LabApp.expose_app_in_browser=True", "--LabApp.news_url=None",  # nothing beyond the loopback
         "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate", *(["--allow-root"] if os.geteuid() == 0 else [])],
        stdout=subprocess.DEVNULL, stderr=open(root / "lab.log", "w"), env=env, start_new_session=True)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 90
        while True:
            try:
                with urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2):
                    break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    pytest.fail("JupyterLab did not start: " + (root / "lab.log").read_text()[-2000:])
                time.sleep(0.5)
        yield base, token, proc
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=20)




def _stats_starts(page, text: str, timeout=120_000) -> None:
    page.wait_for_function(f"(document.querySelector('.shadelab-viewer .sl-stats')?.textContent || '')"
                           f".startsWith({json.dumps(text)})", timeout=timeout)


def test_widget_in_jupyterlab_orbits_switches_methods_and_says_when_disconnected(lab):
    base, token, proc = lab
    with chromium_browser() as browser:
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(f"{base}/lab/tree/widget.ipynb?token={token}", timeout=120_000)
        page.wait_for_function("window.jupyterapp && document.querySelector('.jp-Notebook .jp-Cell')",
                               timeout=120_000)
        page.wait_for_function("window.jupyterapp.shell.currentWidget?.sessionContext?.session?.kernel"
                               "?.status === 'idle'", timeout=120_000)
        page.evaluate("window.jupyterapp.commands.execute('notebook:run-all-cells')")

        # the widget cell's frame arrives over the comm; Python's last cell read the traits
        page.wait_for_function("Number(document.querySelector('.shadelab-viewer')?.dataset.frames) >= 1",
                               timeout=240_000)
        _stats_starts(page, "phong: ")
        stats0, image0 = page.text_content(".sl-stats"), viewer_canvas(page)
        assert "128×128" in stats0 and "px shaded" in stats0

        # drag to orbit: the image changes
        page.locator(".sl-view").scroll_into_view_if_needed()
        n = drag_viewer(page, 3)
        page.wait_for_function(f"Number(document.querySelector('.shadelab-viewer').dataset.frames) > {n}",
                               timeout=120_000)
        page.wait_for_function("document.querySelector('.sl-stats').textContent.includes('128×128')",
                               timeout=120_000)
        page.wait_for_timeout(300)
        image1 = viewer_canvas(page)
        assert image1 != image0

        # switch the method: the image changes and the stats line names it
        page.select_option(".sl-method-a", "gouraud")
        _stats_starts(page, "gouraud: ")
        page.wait_for_timeout(300)
        assert viewer_canvas(page) != image1

        # a bad parameter from the controls: one line in the widget, and the widget goes on
        page.select_option(".sl-method-a", "binary")
        page.fill(".sl-params-a input[data-param='k']", "99")
        page.wait_for_function("!document.querySelector('.sl-error').hidden", timeout=120_000)
        assert page.text_content(".sl-error") == "method: binary: k must be in 1..10, got 99"
        page.fill(".sl-params-a input[data-param='k']", "3")
        _stats_starts(page, "binary:k=3")

        # Python reads back what the user chose (the traits follow the drawn view)
        page.evaluate("""(async () => {
            const nb = window.jupyterapp.shell.currentWidget.content;
            nb.activeCellIndex = nb.widgets.length - 1;
            await window.jupyterapp.commands.execute('notebook:run-cell');
        })()""")
        last_output = ("(() => { const nb = window.jupyterapp.shell.currentWidget.content;"
                       " return JSON.stringify(nb.widgets[nb.widgets.length - 1].model.toJSON().outputs); })()")
        t0, out = time.monotonic(), ""
        while "traits: binary:k=3" not in out and time.monotonic() - t0 < 120:
            page.wait_for_timeout(200)
            out = "".join(o.get("text", "") for o in json.loads(page.evaluate(last_output)))
        assert "traits: binary:k=3" in out, out
        assert re.search(r"traits: binary:k=3,\S+ (\d+\.\d)", out) and not out.strip().endswith(" 0.0"), out

        # the kernel dies: the widget says it is disconnected
        kernels = [p for p in _children(proc.pid)
                   if b"ipykernel" in Path(f"/proc/{p}/cmdline").read_bytes()]
        assert kernels, "no kernel process under JupyterLab"
        for k in kernels:
            os.kill(k, signal.SIGKILL)
        page.wait_for_function("document.querySelector('.sl-stats').textContent.includes('disconnected')",
                               timeout=120_000)
        assert not errors, errors


def test_run_all_on_the_readme_block_draws_what_python_set_last(lab):
    """Run All on the README's widget block: the cell after `w` sets method, azimuth and width while the page
    is still loading. The widget used to show `binary k=3` in its selector over the first 256 x 256 phong
    frame stretched into a 512 x 256 canvas, and never redraw; now the frame drawn is binary:k=3 at
    512 x 256 and the canvas has that size."""
    mesh_path("bunny/bun_zipper.ply")
    base, token, _ = lab
    with chromium_browser() as browser:
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        # a workspace of its own, reset: Lab would otherwise restore the other test's notebook beside it
        page.goto(f"{base}/lab/workspaces/readme/tree/readme.ipynb?token={token}&reset", timeout=120_000)
        page.wait_for_function("window.jupyterapp && document.querySelector('.jp-Notebook .jp-Cell') && "
                               "window.jupyterapp.shell.currentWidget?.context?.path === 'readme.ipynb'",
                               timeout=120_000)
        page.wait_for_function("window.jupyterapp.shell.currentWidget?.sessionContext?.session?.kernel"
                               "?.status === 'idle'", timeout=120_000)
        page.evaluate("window.jupyterapp.commands.execute('notebook:run-all-cells')")
        page.wait_for_function("Number(document.querySelector('.shadelab-viewer')?.dataset.frames) >= 1",
                               timeout=300_000)
        _stats_starts(page, "binary:k=3", timeout=300_000)
        page.wait_for_timeout(1000)  # nothing stale comes after it
        stats = page.text_content(".sl-stats")
        size = page.evaluate("(() => { const c = document.querySelector('.shadelab-viewer .sl-view');"
                             " return [c.width, c.height]; })()")
        assert stats.startswith("binary:k=3") and "512×256" in stats, stats
        assert size == [512, 256], size
        assert page.input_value(".sl-method-a") == "binary"
        assert not errors, errors
