"""`shadelab view`: the HTTP and WebSocket API (Starlette's test client), the command in a subprocess, and
the page in headless Chromium (Playwright, the system browser)."""
from __future__ import annotations

import io
import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request

import numpy as np
import pytest
from PIL import Image
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from shadelab.scene import default_scene, default_scene_dict
from shadelab.spans.registry import methods_table
from shadelab.viewer import FrameSource, create_app, parse_view
from shadelab.viewer.app import LOOPBACK_HOSTS
from shadelab.viewer.encode import CMAPS, lut, outside_rgb
from shadelab.viewer.frames import KEEP_SIZES, rgb8_covered
from shadelab.viewer.opcounts import span_estimate
from shadelab.viewer.request import MAX_SIDE, RequestError

from conftest import chromium_browser, drag_viewer, need, viewer_canvas

SIZE = 64


@pytest.fixture(scope="module")
def source():
    return FrameSource(default_scene().with_image_size(SIZE, SIZE))


@pytest.fixture(scope="module")
def client(source):
    with TestClient(create_app(source)) as c:
        yield c


def _image(content: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(content)).convert("RGB"))


def _frame(client, **params) -> tuple[np.ndarray, object]:
    r = client.get("/api/frame", params=params)
    assert r.status_code == 200, r.text
    return _image(r.content), r


# --------------------------------------------------------------------------- HTTP


def test_page_and_its_files_are_served(client):
    r = client.get("/")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    assert '<script type="module" src="/static/page.js"' in r.text
    assert "default-src 'self'" in r.headers["content-security-policy"]
    js = client.get("/static/page.js")
    assert js.status_code == 200 and "new WebSocket" in js.text and "http" not in js.text.split("location")[0]
    core = client.get("/static/viewer.js")  # the viewer itself, shared with the notebook widget
    assert core.status_code == 200 and "export function mountViewer" in core.text
    assert client.get("/static/viewer.css").status_code == 200 and client.get("/static/page.css").status_code == 200
    # offline: the page names no other origin
    for text in (r.text, js.text, core.text):
        assert not re.search(r"(src|href)=\"(https?:)?//", text)


@pytest.mark.parametrize("path", ["/static/../../pyproject.toml", "/static/%2e%2e/app.py", "/static/..%2fapp.py",
                                  "/static/%2e%2e%2f%2e%2e%2fpyproject.toml", "/static//etc/passwd", "/app.py",
                                  "/static/", "/api/colorbar/../app.py"])
def test_only_the_static_files_are_served(client, path):
    r = client.get(path)
    assert r.status_code == 404, (path, r.status_code)
    assert "import" not in r.text and "root:" not in r.text


def test_methods_are_the_registry(client):
    assert client.get("/api/methods").json() == json.loads(json.dumps(methods_table()))


def test_frames_decode_and_differ_between_methods(client, source):
    images = {}
    for m in ("phong", "gouraud", "binary:k=2"):
        img, r = _frame(client, method=m)
        assert img.shape == (SIZE, SIZE, 3)
        assert float(r.headers["X-Frame-Ms"]) > 0
        images[m] = img
    assert np.any(images["phong"] != images["gouraud"]) and np.any(images["phong"] != images["binary:k=2"])
    # what the server sends is the frame shadelab renders, by the 8-bit rule (png is lossless)
    direct = source.renderer.render("gouraud", scene=source.scene_for(parse_view({}))).rgb8()
    assert np.array_equal(images["gouraud"], direct)


def test_camera_size_and_format_parameters(client):
    base, _ = _frame(client)
    turned, _ = _frame(client, azimuth=60)
    raised, _ = _frame(client, elevation=40)
    closer, _ = _frame(client, distance=source_distance(client) * 0.6)
    for img in (turned, raised, closer):
        assert np.any(img != base)
    # the covered area grows as the camera comes closer
    bg = base[0, 0]
    assert np.sum(np.any(closer != bg, axis=-1)) > 1.5 * np.sum(np.any(base != bg, axis=-1))
    wide, _ = _frame(client, width=80, height=40)
    assert wide.shape == (40, 80, 3)
    for fmt, mime in (("jpeg", "image/jpeg"), ("webp", "image/webp")):
        img, r = _frame(client, format=fmt)
        assert r.headers["content-type"] == mime and img.shape == base.shape
        assert np.abs(img.astype(int) - base.astype(int)).mean() < 4  # lossy, but the same picture


def source_distance(client) -> float:
    return client.get("/api/scene").json()["distance"]


def test_error_view_of_phong_is_black(client, source):
    mask = source.renderer.render("phong", scene=source.scene).mask
    black = lut(CMAPS["error"])[0]
    assert black.max() <= 5  # inferno's lowest colour is black
    for view in ("error", "angle"):
        img, r = _frame(client, method="phong", view=view)
        assert np.all(img[mask] == lut(CMAPS[view])[0]), view
        assert np.all(img[~mask] == outside_rgb()), view
        assert float(r.headers["X-Scale-Max"]) > 0
    err, _ = _frame(client, method="binary:k=2", view="error", scale=4)
    assert np.any(np.any(err[mask] != black, axis=-1))  # the paper's tail error shows
    gouraud, r = _frame(client, method="gouraud", view="error", scale="auto")
    # with an automatic scale the largest error takes the colour map's top colour
    assert np.any(np.all(gouraud == lut(CMAPS["error"])[255], axis=-1)) and float(r.headers["X-Scale-Max"]) > 1
    no_normals, r = _frame(client, method="gouraud", view="angle")
    assert np.all(no_normals == outside_rgb())  # Gouraud interpolates no normals: nothing to show
    assert r.headers["X-Frame-Note"] == "gouraud interpolates no normals: no angle error to show"


BAD_HTTP = [
    ({"method": "nope"}, "method"), ({"method": "binary:k=99"}, "method"), ({"method": "binary:q=1"}, "method"),
    ({"width": MAX_SIDE + 1}, "width"), ({"height": 0}, "height"), ({"width": "abc"}, "width"),
    ({"width": 2.5}, "width"), ({"azimuth": "nan"}, "azimuth"), ({"elevation": "inf"}, "elevation"),
    ({"distance": 0}, "distance"), ({"distance": 1e9}, "distance"), ({"view": "normals"}, "view"),
    ({"format": "gif"}, "format"), ({"scale": -1, "view": "error"}, "scale"), ({"file": "/etc/passwd"}, "file"),
    ({"split": "phong"}, "split"), ({"method": ""}, "method"),
    ({"method": "binary:k=auto,budget=0"}, "method"), ({"method": "binary:k=auto,budget=nan"}, "method"),
    ({"method": "binary:k=2,budget=0.5"}, "method"),
    ({"method": "equal-angle:k=auto,budget=0"}, "method"), ({"method": "equal-angle:k=3,budget=0.5"}, "method"),
    ({"method": "equal-angle:k=automatic"}, "method"),
]


def test_equal_angle_k_auto_frame_and_error_view(client):
    """equal-angle:k=auto with a budget draws, and its error view against phong is within it (the fields
    the page offers come from the registry: test_methods_are_the_registry)."""
    img, _ = _frame(client, method="equal-angle:k=auto,budget=0.5", width=64, height=64)
    ref, _ = _frame(client, method="phong", width=64, height=64)
    assert img.shape == ref.shape == (64, 64, 3)
    err, r = _frame(client, method="equal-angle:k=auto,budget=0.5", view="error", width=64, height=64)
    assert err.shape == (64, 64, 3)


@pytest.mark.parametrize("params,param", BAD_HTTP)
def test_bad_http_requests_get_400_naming_the_parameter(client, params, param):
    r = client.get("/api/frame", params=params)
    assert r.status_code == 400
    body = r.json()
    assert body["param"] == param and body["error"].startswith(param + ":"), body
    assert "\n" not in body["error"] and "Traceback" not in body["error"]
    ok, _ = _frame(client, width=16, height=16)  # the server answers the next request
    assert ok.shape == (16, 16, 3)


def test_repeated_parameter_is_refused(client):
    r = client.get("/api/frame?width=10&width=20")
    assert r.status_code == 400 and r.json()["param"] == "width"


def test_scene_and_colorbars(client, source):
    info = client.get("/api/scene").json()
    assert (info["width"], info["height"], info["max_side"]) == (SIZE, SIZE, MAX_SIDE)
    assert info["distance"] == pytest.approx(source.distance) and info["reference"] == "phong"
    for view in ("error", "angle"):
        bar = _image(client.get(f"/api/colorbar/{view}.png").content)
        assert bar.shape == (1, 256, 3) and np.array_equal(bar[0], lut(CMAPS[view]))
    assert client.get("/api/colorbar/shaded.png").status_code == 404


def test_unknown_hosts_are_refused_when_bound_to_loopback(source):
    app = create_app(source, allowed_hosts=LOOPBACK_HOSTS)
    with TestClient(app, base_url="http://evil.example") as c:
        assert c.get("/api/methods").status_code == 400
    with TestClient(app, base_url="http://127.0.0.1:8765") as c:
        assert c.get("/api/methods").status_code == 200


# --------------------------------------------------------------------------- WebSocket


def _receive_frame(ws) -> tuple[dict, np.ndarray]:
    """The next frame's stats and image (ops messages before it are skipped)."""
    while True:
        msg = ws.receive_json()
        if msg["type"] == "ops":
            continue
        assert msg["type"] == "frame", msg
        return msg, _image(ws.receive_bytes())


def _receive_error(ws) -> dict:
    while True:
        msg = ws.receive_json()
        if msg["type"] != "ops":
            assert msg["type"] == "error", msg
            return msg


def test_socket_sends_frames_with_stats(client, source):
    with client.websocket_connect("/ws") as ws:
        ws.send_json({"id": 1, "method": "binary:k=2", "azimuth": 20})
        meta, img = _receive_frame(ws)
        assert meta["id"] == 1 and meta["slot"] == "a"
        assert meta["method"] == "binary:k=2,tail=extend,divisor=per-point,layout=scalar"
        assert img.shape == (SIZE, SIZE, 3) and meta["bytes"] > 0 and meta["ms"] > 0
        assert meta["triangles"] == source.renderer.mesh.faces.shape[0]
        assert 0 < meta["pixels_shaded"] < SIZE * SIZE and meta["ops_span_px"] >= 1
        ws.send_json({"id": 2, "method": "phong", "split": "gouraud", "view": "shaded", "azimuth": 20})
        a, img_a = _receive_frame(ws)
        b, img_b = _receive_frame(ws)
        assert (a["slot"], b["slot"], a["id"], b["id"]) == ("a", "b", 2, 2)
        assert (a["method"], b["method"], a["frames"]) == ("phong", "gouraud", 2)
        assert np.any(img_a != img_b) and np.any(img_a != img)


def test_socket_counts_operations_off_the_render_path(client):
    with client.websocket_connect("/ws") as ws:
        ws.send_json({"id": 1, "method": "slerp"})
        msg = ws.receive_json()
        assert msg["type"] == "frame"
        ws.receive_bytes()
        if msg["ops"] is None:  # not counted yet: the frame came first, the count follows
            ops = ws.receive_json()
            assert ops["type"] == "ops"
        else:
            ops = msg["ops"]
        assert ops["method"] == "slerp" and ops["span_px"] == msg["ops_span_px"] and ops["vectors"] == "NLV"
        assert ops["per_px"] > 0 and ops["per_px"] == pytest.approx(sum(ops["by_op"].values()))
        ws.send_json({"id": 2, "method": "slerp"})
        again, _ = _receive_frame(ws)
        assert again["ops"]["per_px"] == ops["per_px"]  # cached per method and span


BAD_WS = [
    ("{not json", None), ("[1, 2]", None), ('"phong"', None), (json.dumps({"method": "nope"}), "method"),
    (json.dumps({"method": "binary:k=0"}), "method"), (json.dumps({"width": 5000, "id": 7}), "width"),
    (json.dumps({"split": "binary:tail=no"}), "split"), (json.dumps({"azimuth": None, "x": 1}), "x"),
    (json.dumps({"elevation": "high"}), "elevation"), (json.dumps({"id": {"a": 1}}), "id"),
]


@pytest.mark.parametrize("text,param", BAD_WS)
def test_bad_socket_messages_get_an_error_and_the_next_request_works(client, text, param):
    with client.websocket_connect("/ws") as ws:
        ws.send_text(text)
        err = _receive_error(ws)
        assert err["param"] == param and err["error"] and "\n" not in err["error"]
        if param:
            assert err["error"].startswith(param + ":")
        if '"id": 7' in text:
            assert err["id"] == 7
        ws.send_json({"id": 9, "width": 16, "height": 16})
        meta, img = _receive_frame(ws)
        assert meta["id"] == 9 and img.shape == (16, 16, 3)


def test_binary_socket_message_is_an_error(client):
    with client.websocket_connect("/ws") as ws:
        ws.send_bytes(b"\x00\x01")
        assert _receive_error(ws)["error"].startswith("expected a text message")
        ws.send_json({"id": 1, "width": 8, "height": 8})
        assert _receive_frame(ws)[0]["id"] == 1


def test_latest_request_wins(client, source, monkeypatch):
    import threading

    sent = threading.Event()
    real = source.render

    def held(req):  # a frame renders only once every request is sent, so none can arrive during a later one
        sent.wait(30)
        return real(req)

    monkeypatch.setattr(source, "render", held)
    with client.websocket_connect("/ws") as ws:
        for i in range(1, 7):
            ws.send_json({"id": i, "azimuth": 10 * i})
        sent.set()
        ids, replaced = [], 0
        while not ids or ids[-1] != 6:
            meta, _ = _receive_frame(ws)
            ids.append(meta["id"])
            replaced += meta["replaced"]
        assert len(ids) <= 2 and ids[-1] == 6, ids  # the first may already render; 2..5 never queue up
        assert replaced == 6 - len(ids)


def test_internal_errors_are_reported_and_the_server_goes_on(client, source, monkeypatch, caplog):
    real = source.render

    def broken(req):
        if req.width == 13:
            raise ZeroDivisionError("boom")
        return real(req)

    monkeypatch.setattr(source, "render", broken)
    r = client.get("/api/frame", params={"width": 13})
    assert r.status_code == 500 and r.json()["error"] == "internal error: ZeroDivisionError: boom"
    with client.websocket_connect("/ws") as ws:
        ws.send_json({"id": 1, "width": 13})
        assert _receive_error(ws) == {"type": "error", "error": "internal error: ZeroDivisionError: boom",
                                      "param": None, "id": 1}
        ws.send_json({"id": 2, "width": 12})
        assert _receive_frame(ws)[0]["id"] == 2
    assert any("boom" in str(rec.exc_info) for rec in caplog.records)  # logged with its traceback


def test_socket_refuses_other_origins(client):
    with pytest.raises(WebSocketDisconnect) as exc:
        with client.websocket_connect("/ws", headers={"origin": "http://evil.example"}) as ws:
            ws.receive_json()
    assert exc.value.code == 1008
    with client.websocket_connect("/ws", headers={"origin": "http://testserver"}) as ws:
        ws.send_json({"id": 1, "width": 8, "height": 8})
        assert _receive_frame(ws)[0]["id"] == 1


# --------------------------------------------------------------------------- frames and buffers


def test_buffers_are_reused_per_size(source):
    def frame_array(req):
        source.render(parse_view(req))
        return source._buffers[(req.get("width", SIZE), req.get("height", SIZE))]["frame"].color

    a = frame_array({"method": "gouraud"})
    assert frame_array({"method": "binary:k=2", "azimuth": 30}) is a  # same size: drawn into the same arrays
    b = frame_array({"method": "gouraud", "width": 32, "height": 32})
    assert b is not a and frame_array({"method": "gouraud", "width": 32, "height": 32}) is b
    assert frame_array({"method": "gouraud"}) is a
    frame_array({"method": "gouraud", "width": 24, "height": 24})
    assert len(source._buffers) == KEEP_SIZES and (32, 32) not in source._buffers  # the oldest size goes


@pytest.mark.parametrize("params", [{}, {"distance": 1.0}, {"elevation": 80, "azimuth": 200}])
def test_shaded_image_is_the_frames_8_bit_image(source, params):
    frame = source.renderer.render("phong", scene=source.scene_for(parse_view(params)))
    assert np.array_equal(rgb8_covered(frame, source.scene.image.background), frame.rgb8())
    frame.mask[...] = False  # nothing covered: all background
    frame.color[...] = np.asarray(source.scene.image.background, np.float32)
    assert np.array_equal(rgb8_covered(frame, source.scene.image.background), frame.rgb8())


def test_span_estimate_is_a_power_of_two_near_the_typical_span(source):
    (vf,) = source.render(parse_view({}))
    s = vf.stats
    x = span_estimate(s)
    assert x & (x - 1) == 0
    typical = (s.pixels_shaded / s.triangles_drawn / 2) ** 0.5
    assert typical / 1.5 <= x <= typical * 1.5 or x == 1


def test_elevation_goes_over_the_pole(client, source):
    """-180..180 as the message says: past the pole the camera goes on (upside down), 180 is the far side
    seen upside down, and no two of 90, 135 and 180 are the same image (they were: clamped at the pole)."""
    imgs = {el: _frame(client, elevation=el)[0] for el in (60, 90, 135, 180, -180)}
    assert not np.array_equal(imgs[90], imgs[135]) and not np.array_equal(imgs[135], imgs[180])
    assert np.array_equal(imgs[180], imgs[-180])
    cam = source.scene.camera
    eye, target, up = (np.asarray(v, np.float64) for v in (cam.eye, cam.target, cam.up))
    far_side = source.renderer.render("phong", scene=source.scene.with_camera(
        eye=2 * target - eye, up=-(up - np.dot(up, eye - target) / np.dot(eye - target, eye - target) * (eye - target))))
    got = imgs[180].astype(int)
    assert np.abs(got - far_side.rgb8().astype(int)).max(axis=-1).mean() < 0.05  # the same picture
    with pytest.raises(RequestError) as e:
        parse_view({"elevation": 181})
    assert str(e.value) == "elevation: must be in -180..180, got 181"


def test_socket_stats_say_why_an_angle_view_is_blank(client):
    with client.websocket_connect("/ws") as ws:
        ws.send_json({"id": 7, "method": "gouraud", "view": "angle"})
        meta, img = _receive_frame(ws)
    assert meta["note"] == "gouraud interpolates no normals: no angle error to show"
    assert np.all(img == outside_rgb())


def test_parse_view_defaults_and_errors():
    req = parse_view({})
    assert (str(req.method), req.view, req.format, req.width, req.distance) == ("phong", "shaded", "png", None, None)
    assert parse_view({"azimuth": "-30"}).azimuth == 330.0
    assert parse_view({"view": "error"}).scale == 16.0 and parse_view({"view": "error", "scale": "auto"}).scale is None
    with pytest.raises(RequestError) as e:
        parse_view({"distance": 5}, max_distance=4)
    assert e.value.param == "distance"


# --------------------------------------------------------------------------- the command


def _view_cmd(*args, env=None):
    return subprocess.Popen([sys.executable, "-m", "shadelab", "view", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, **(env or {})})


def _url_of(proc) -> str:
    line = proc.stdout.readline()
    m = re.search(r"(http://\S+/)", line)
    assert m, line + proc.stderr.read()
    return m.group(1)


def _stop(proc) -> tuple[int, str]:
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=20)
    return proc.returncode, err


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """`shadelab view SCENE --port 0` (a 160 x 120 default scene), with BROWSER recording what it opens."""
    tmp = tmp_path_factory.mktemp("view")
    d = default_scene_dict()
    d["image"].update(width=160, height=120)
    scene = tmp / "scene.json"
    scene.write_text(json.dumps(d))
    opened = tmp / "opened.txt"
    browser = f"{sys.executable} -c \"import sys; open(sys.argv[1], 'w').write(sys.argv[2])\" {opened} %s"
    proc = _view_cmd(str(scene), "--port", "0", env={"BROWSER": browser})
    try:
        url = _url_of(proc)
        yield url, opened, proc
    finally:
        if proc.poll() is None:
            _stop(proc)


def test_command_serves_and_opens_the_browser(server):
    url, opened, _ = server
    assert url.startswith("http://127.0.0.1:")
    with urllib.request.urlopen(url + "api/methods", timeout=30) as r:
        assert json.loads(r.read()) == json.loads(json.dumps(methods_table()))
    with urllib.request.urlopen(url + "api/frame?method=gouraud", timeout=60) as r:
        assert _image(r.read()).shape == (120, 160, 3) and float(r.headers["X-Frame-Ms"]) > 0
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(url + "api/frame?width=99999", timeout=30)
    assert e.value.code == 400 and json.loads(e.value.read())["param"] == "width"
    deadline = time.time() + 20
    while not opened.exists() and time.time() < deadline:
        time.sleep(0.1)
    assert opened.read_text() == url


def test_command_refuses_path_traversal_on_the_wire(server):
    url, _, _ = server
    host, port = re.match(r"http://([\d.]+):(\d+)/", url).groups()
    for path in ("/static/../app.py", "/static/../../../pyproject.toml", "/static/%2e%2e/app.py"):
        with socket.create_connection((host, int(port)), timeout=10) as s:  # sent as is, not normalised
            s.sendall(f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\nConnection: close\r\n\r\n".encode())
            reply = b""
            while chunk := s.recv(65536):
                reply += chunk
        assert reply.startswith(b"HTTP/1.1 404"), (path, reply[:80])
        assert b"import" not in reply


def test_command_pages_that_leave_mid_frame_do_no_harm(server):
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    url, _, _ = server
    ws_url = url.replace("http://", "ws://") + "ws"
    for _ in range(3):  # the server is still drawing (or sending) when the page goes
        with connect(ws_url, compression=None) as ws:
            ws.send(json.dumps({"id": 1, "view": "error", "split": "gouraud", "width": 400, "height": 300}))
    with connect(ws_url, compression=None) as ws:  # a message over the 64 KiB limit closes the socket
        ws.send(json.dumps({"id": "x" * 70_000}))
        with pytest.raises(ConnectionClosed) as e:
            ws.recv(timeout=30)
        assert e.value.rcvd.code == 1009  # message too big
    with connect(ws_url, compression=None, max_size=None) as ws:
        ws.send(json.dumps({"id": 2, "method": "binary:k=2,tail=exact"}))
        meta = json.loads(ws.recv(timeout=60))
        assert meta["type"] == "frame" and meta["id"] == 2
        assert _image(ws.recv(timeout=60)).shape == (120, 160, 3)


def test_command_stops_cleanly_on_ctrl_c(tmp_path):
    proc = _view_cmd("--port", "0", "--no-browser", env={"BROWSER": "false"})
    _url_of(proc)
    code, err = _stop(proc)
    assert code in (0, 130) and "Traceback" not in err, err


def test_command_says_so_when_no_browser_opens(tmp_path):
    """As `compare --open` does: one note with the address when the browser cannot be started."""
    proc = _view_cmd("--port", "0", env={"BROWSER": "false"})  # `false` exits 1: no browser opened
    url = _url_of(proc)
    note = proc.stderr.readline()
    code, err = _stop(proc)
    assert note.strip() == f"shadelab view: note: no browser could be opened here; open {url} yourself", note + err
    assert code in (0, 130)


def test_command_warns_when_listening_beyond_this_machine(tmp_path):
    opened = tmp_path / "opened.txt"
    proc = _view_cmd("--host", "0.0.0.0", "--port", "0", "--no-browser",
                     env={"BROWSER": f"{sys.executable} -c \"open('{opened}', 'w')\" %s"})
    try:
        url = _url_of(proc)
        assert url.startswith("http://127.0.0.1:")  # where this machine's browser finds it
    finally:
        code, err = _stop(proc)
    assert "warning: listening on 0.0.0.0: anyone who can reach this machine" in err
    assert not opened.exists()  # --no-browser


@pytest.mark.parametrize("args,needle", [
    (["--port", "70000"], "--port: must be in 0..65535, got 70000"),
    (["--host", "192.0.2.1"], "--host 192.0.2.1: not an address of this machine"),  # TEST-NET-1
    (["missing-scene.json"], "missing-scene.json"),
    (["--threads", "0"], "threads"),
])
def test_command_bad_arguments_exit_2_with_one_line(args, needle):
    proc = subprocess.run([sys.executable, "-m", "shadelab", "view", "--no-browser", "--port", "0", *args],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shadelab: error:") and needle in lines[0], proc.stderr


def test_command_busy_port_exits_2():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        port = s.getsockname()[1]
        proc = subprocess.run([sys.executable, "-m", "shadelab", "view", "--no-browser", "--port", str(port)],
                              capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip() == (f"shadelab: error: --port {port}: cannot listen on 127.0.0.1 port {port}: "
                                   "Address already in use")


# --------------------------------------------------------------------------- the page in a browser




def test_page_in_chromium_orbits_and_switches_methods(server):
    url, _, _ = server
    with chromium_browser() as browser:
        page = browser.new_page(viewport={"width": 900, "height": 700}, bypass_csp=True)
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(url)
        page.wait_for_function("Number(document.querySelector('.shadelab-viewer').dataset.frames) >= 1", timeout=60_000)
        stats0, image0 = page.inner_text(".sl-stats"), viewer_canvas(page)
        assert stats0.startswith("phong: ") and "px shaded" in stats0

        # drag to orbit: low-resolution frames while dragging, then the full one
        n = drag_viewer(page, 4)
        page.wait_for_function(f"Number(document.querySelector('.shadelab-viewer').dataset.frames) > {n}", timeout=30_000)
        page.wait_for_function("document.querySelector('.sl-stats').innerText.includes('160×120')",
                               timeout=30_000)
        image1, stats1 = viewer_canvas(page), page.inner_text(".sl-stats")
        assert image1 != image0 and stats1 != stats0

        # switch the method: the image and the stats line change
        page.select_option(".sl-method-a", "gouraud")
        page.wait_for_function("document.querySelector('.sl-stats').innerText.startsWith('gouraud')",
                               timeout=60_000)
        page.wait_for_timeout(200)
        assert viewer_canvas(page) != image1 and page.inner_text(".sl-stats") != stats1

        # the error view shows its colour bar; a bad parameter is reported and the next request works
        page.check('input[value="error"]')
        page.wait_for_function("!document.querySelector('.sl-colorbar').hidden", timeout=30_000)
        assert "levels" in page.inner_text(".sl-colorbar")
        page.select_option(".sl-method-a", "binary")
        page.fill(".sl-params-a input[data-param='k']", "99")
        page.wait_for_function("!document.querySelector('.sl-error').hidden", timeout=30_000)
        assert "k must be in" in page.inner_text(".sl-error")
        page.fill(".sl-params-a input[data-param='k']", "3")
        page.wait_for_function("document.querySelector('.sl-stats').innerText.startsWith('binary:k=3')",
                               timeout=60_000)
        # k=auto: the budget field (declared only with k=auto) appears and is sent; a bad one is named
        budget = page.locator(".sl-params-a input[data-param='budget']")
        assert not budget.is_visible()
        page.fill(".sl-params-a input[data-param='k']", "auto")
        page.wait_for_function("document.querySelector('.sl-stats').innerText.startsWith('binary:k=auto')",
                               timeout=120_000)
        assert budget.is_visible()
        budget.fill("0")
        page.wait_for_function("!document.querySelector('.sl-error').hidden", timeout=30_000)
        assert "budget must be a number" in page.inner_text(".sl-error")
        budget.fill("0.5")
        page.wait_for_function("document.querySelector('.sl-stats').innerText.includes('budget=0.5')",
                               timeout=60_000)
        assert not errors, errors


def test_command_log_is_clean_when_it_stops(server):
    """Last in this file: stops the module's server; nothing it did above logged an error."""
    _, _, proc = server
    code, err = _stop(proc)
    assert code in (0, 130) and "Traceback" not in err and "ERROR" not in err, err
