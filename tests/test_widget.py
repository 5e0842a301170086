"""`shadelab.widget`: its Python side (traits, `frame`, the messages it exchanges with its front end), without a
browser; the front end in JupyterLab is tests/test_notebook.py's."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

import shadelab
from shadelab import MethodSpecError
from shadelab.scene import default_scene
from shadelab.viewer.request import RequestError, parse_view
from shadelab.viewer.widget import ViewerWidget

from conftest import mesh_path

SIZE = 48


class Front:
    """Stands in for the widget's front end: records what the kernel sends, sends what the page would."""

    def __init__(self, w: ViewerWidget):
        self.w, self.got = w, []
        w.send = lambda content, buffers=None: self.got.append((content, buffers))

    def request(self, **req):
        self.w._on_custom(self.w, {"type": "request", "request": req}, [])

    def wait(self, pred, timeout=120.0):
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            hits = [(c, b) for c, b in list(self.got) if pred(c)]
            if hits:
                return hits[-1]
            time.sleep(0.02)
        raise AssertionError(f"no such message in {[c for c, _ in self.got]}")


@pytest.fixture(scope="module")
def w():
    wid = shadelab.widget(default_scene(), methods=["phong", "gouraud", "binary"], size=SIZE)
    yield wid
    wid.close()


def test_widget_offers_the_methods_asked_for_and_the_scene(w):
    assert isinstance(w, ViewerWidget)
    assert [m["name"] for m in w._methods] == ["phong", "gouraud", "binary"]
    assert w.method == "phong" and (w.width, w.height) == (SIZE, SIZE) and w.view == "shaded"
    assert w._scene["triangles"] > 0 and w._scene["reference"] == "phong" and w.distance == w._scene["distance"]
    Front(w).request(id=0)  # the colour bars are made once the first frame has gone
    t0 = time.monotonic()
    while not w._colorbars and time.monotonic() - t0 < 60:
        time.sleep(0.05)
    assert set(w._colorbars) == {"error", "angle"} and w._colorbars["error"].startswith("data:image/png;base64,")
    # the front end is the viewer's own page logic, mounted by the widget's module
    assert "export function mountViewer" in w._esm and "export default" in w._esm and "sl-stats" in w._esm


def test_frame_is_the_current_view_as_a_frame(w):
    w.method, w.azimuth = "gouraud", 40.0
    f = w.frame
    assert isinstance(f, shadelab.Frame) and f.method == "gouraud" and f.color.shape == (SIZE, SIZE, 3)
    sc = w._source.scene_for(parse_view({"azimuth": 40.0, "width": SIZE, "height": SIZE}))
    ref = shadelab.render(sc, "gouraud")
    assert np.array_equal(f.rgb8(), ref.rgb8())
    w.azimuth = 0.0
    assert not np.array_equal(w.frame.rgb8(), ref.rgb8())  # the camera moved back


def test_python_sets_the_view_and_the_frame_goes_to_the_front_end(w):
    front = Front(w)
    w.method = "binary:k=3"
    meta, buffers = front.wait(lambda c: c.get("type") == "frame" and c["method"].startswith("binary:k=3"))
    assert w.method == "binary:k=3,tail=extend,divisor=per-point,layout=scalar"  # as the registry spells it
    assert meta["width"] == SIZE and len(buffers) == 1 and bytes(buffers[0][:4]) == b"\x89PNG"
    w.width = 32
    meta, _ = front.wait(lambda c: c.get("type") == "frame" and c["width"] == 32)
    assert meta["height"] == SIZE
    w.width = SIZE


@pytest.mark.parametrize("trait, value, error, needle", [
    ("method", "binary:k=99", MethodSpecError, "k must be in"),
    ("method", "nosuch", MethodSpecError, "nosuch"),
    ("split", "binary:tail=sideways", MethodSpecError, "tail"),
    ("view", "sideways", RequestError, "view: must be one of"),
    ("width", 0, RequestError, "width: must be an integer"),
    ("elevation", 500.0, RequestError, "elevation"),
    ("distance", -1.0, RequestError, "distance"),
])
def test_bad_values_from_python_raise_and_change_nothing(w, trait, value, error, needle):
    before = getattr(w, trait)
    with pytest.raises(error, match=needle):
        setattr(w, trait, value)
    assert getattr(w, trait) == before
    assert issubclass(error, ValueError)


def test_bad_request_from_the_front_end_is_one_line_and_the_next_works(w):
    front = Front(w)
    front.request(id=1, method="binary:k=99", width=SIZE, height=SIZE)
    err, _ = front.wait(lambda c: c.get("type") == "error")
    assert err == {"type": "error", "error": "method: binary: k must be in 1..10, got 99", "param": "method",
                   "id": 1}
    front.request(id=2, method="gouraud", width=SIZE, height=SIZE, azimuth=10)
    meta, buffers = front.wait(lambda c: c.get("type") == "frame" and c["id"] == 2)
    assert meta["method"] == "gouraud" and buffers
    front.request(id=3, width="big")
    assert front.wait(lambda c: c.get("id") == 3)[0]["param"] == "width"


def test_front_end_requests_latest_wins(w):
    front = Front(w)
    for i in range(1, 9):
        front.request(id=i, azimuth=5 * i, width=SIZE, height=SIZE)
    front.wait(lambda c: c.get("type") == "frame" and c["id"] == 8)
    time.sleep(0.3)
    ids = [c["id"] for c, _ in front.got if c.get("type") == "frame"]
    assert ids[-1] == 8 and len(ids) < 8, ids  # requests that came while a frame rendered were replaced
    assert sum(c["replaced"] for c, _ in front.got if c.get("type") == "frame") == 8 - len(ids)


def test_what_the_front_end_saves_sets_the_traits_and_sends_nothing_back(w):
    front = Front(w)
    synced = []
    w._send = lambda msg, buffers=None: synced.append(msg)  # the state updates ipywidgets would send
    try:
        # the view the user dragged to, once drawn
        w._on_custom(w, {"type": "saved", "view": {"azimuth": 77.0, "method": "gouraud", "width": 5}}, [])
        assert w.azimuth == 77.0 and w.method == "gouraud" and w.width == SIZE  # the size stays Python's
        w._on_custom(w, {"type": "saved", "view": {"azimuth": 10.0, "method": "nosuch"}}, [])
        assert w.azimuth == 77.0 and w.method == "gouraud"  # a bad one changes nothing
        time.sleep(0.5)
        assert not [c for c, _ in front.got if c.get("type") == "frame"] and not synced, synced
        w.azimuth = 5.0  # from Python: synced to the front end, and its frame sent
        assert any(m.get("state", {}).get("azimuth") == 5.0 for m in synced), synced
        front.wait(lambda c: c.get("type") == "frame" and c["id"].startswith("py"))
    finally:
        del w._send
        w.azimuth = 0.0


def test_split_and_error_views_reach_the_front_end(w):
    front = Front(w)
    front.request(id="s", method="gouraud", split="phong", view="error", width=SIZE, height=SIZE)
    front.wait(lambda c: c.get("id") == "s" and c.get("slot") == "b")
    a = [c for c, _ in front.got if c.get("id") == "s" and c.get("type") == "frame"]
    assert [c["slot"] for c in a] == ["a", "b"] and a[0]["scale"]["unit"] == "levels"


def test_widget_of_a_mesh_file_frames_it(tmp_path):
    wid = shadelab.widget(mesh_path("spot/spot_triangulated.obj"), methods="gouraud", size=(40, 30))
    try:
        assert wid._scene["mesh"] == "spot_triangulated.obj" and (wid.width, wid.height) == (40, 30)
        f = wid.frame
        assert f.method == "gouraud" and f.mask.mean() > 0.05  # the mesh is in view
    finally:
        wid.close()


def test_bad_arguments_to_widget_name_the_problem(tmp_path):
    with pytest.raises(MethodSpecError, match="nosuch"):
        shadelab.widget(None, methods=["phong", "nosuch"])
    with pytest.raises(shadelab.SceneError):
        shadelab.widget({"version": 1, "nonsense": 1})
    with pytest.raises(shadelab.MeshError, match="missing.obj"):
        shadelab.widget(tmp_path / "missing.obj")


def test_traits_python_set_before_the_first_request_win_over_the_pages_first_request():
    """Run All on the README's block: the cell after the widget's sets method, azimuth and width while the
    page is still loading, so the kernel's frame for them reaches no page, and the page's first request
    carries the traits it was made with (phong, 48 x 48). That request is answered with Python's values,
    and its echo does not reset the traits; the canvas takes the frame's size (viewer.js `draw`)."""
    wid = shadelab.widget(default_scene(), methods=["phong", "gouraud", "binary"], size=SIZE)
    try:
        wid.method = "binary:k=3"
        wid.azimuth = 40.0
        wid.width = 2 * SIZE
        time.sleep(0.5)  # the kernel's own frames go to a page that is not there yet
        front = Front(wid)
        stale = {"id": 1, "method": "phong", "azimuth": 0.0, "elevation": 0.0, "distance": wid.distance,
                 "width": SIZE, "height": SIZE, "view": "shaded", "format": "png"}
        front.request(**stale)
        meta, _ = front.wait(lambda c: c.get("type") == "frame" and c["id"] == 1, timeout=600)  # a compile
        assert meta["method"].startswith("binary:k=3") and (meta["width"], meta["height"]) == (2 * SIZE, SIZE)
        wid._on_custom(wid, {"type": "saved", "id": 1, "view": {k: stale[k] for k in
                                                                ("method", "view", "azimuth", "elevation",
                                                                 "distance")}}, [])
        assert wid.method.startswith("binary:k=3") and wid.azimuth == 40.0 and wid.width == 2 * SIZE
        front.request(id=2, method="gouraud", width=SIZE, height=SIZE)  # later requests are the page's own
        meta, _ = front.wait(lambda c: c.get("type") == "frame" and c["id"] == 2)
        assert meta["method"] == "gouraud" and meta["width"] == SIZE
    finally:
        wid.close()
    js = (Path(shadelab.__file__).parent / "viewer" / "static" / "viewer.js").read_text()
    assert "full ? a.meta.width" in js  # the canvas follows the frame drawn, not the traits
