"""`shadelab.widget`: the live viewer in a notebook (JupyterLab, Notebook 7, VS Code), on anywidget.

    w = shadelab.widget("examples/bunny.json", methods=["phong", "gouraud", "binary"], size=256)
    w                                   # orbit by drag, zoom by wheel, pick a method, error views, split
    w.method = "binary:k=3"; w.azimuth = 40; w.width = 512     # Python sets the view, method and size
    w.frame                             # the current view as a shadelab.Frame

It is not a second viewer: the same page logic (`static/viewer.js`, mounted by `static/widget.js`) and the
same frame stream (`viewer.stream`: request checking, latest request wins, stats, operation counts) as
`shadelab view`, carried over the widget's comm instead of a WebSocket: requests go in as custom messages, a
frame comes out as one message with its encoded image as a binary buffer. No HTTP server, no port. The
stream runs on one event loop in a background thread of the kernel, so frames flow while no cell runs.
A bad method or parameter set from Python raises `MethodSpecError`; from the widget's controls, the widget
shows the one-line message and goes on. When the kernel dies, the widget says it is disconnected.
"""
from __future__ import annotations

import asyncio
import atexit
import base64
import functools
import itertools
import threading
from pathlib import Path

try:
    import anywidget
    import traitlets
except ImportError as exc:  # the optional extra
    raise ImportError("shadelab.widget needs anywidget: pip install 'shadelab[notebook]'") from exc

from ..spans.registry import methods_table, parse_method
from .encode import CMAPS, colorbar_png
from .frames import FrameSource
from .opcounts import OpsCounter, scene_vectors
from .request import parse_view
from .stream import FrameStream, client_info

STATIC = Path(__file__).parent / "static"
#: the traits a view request is made of (width and height are the widget's size; drag frames ask half)
VIEW_TRAITS = ("method", "split", "view", "azimuth", "elevation", "distance", "width", "height")
#: the traits the front end reports back once a view it asked for is drawn (the size is Python's)
SAVED_TRAITS = VIEW_TRAITS[:6]


@functools.cache
def _loop() -> asyncio.AbstractEventLoop:
    """The event loop every widget's stream runs on, in a daemon thread of its own (its streams are
    cancelled when the interpreter exits)."""
    loop = asyncio.new_event_loop()
    threading.Thread(target=loop.run_forever, name="shadelab-widget", daemon=True).start()

    async def cancel_all():
        tasks = [t for t in asyncio.all_tasks() if t is not asyncio.current_task()]
        for t in tasks:
            t.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)

    def stop():
        try:
            asyncio.run_coroutine_threadsafe(cancel_all(), loop).result(timeout=2)
        except Exception:  # noqa: BLE001 - exiting anyway
            pass
        loop.call_soon_threadsafe(loop.stop)

    atexit.register(stop)
    return loop


def _scene_and_mesh(scene_or_mesh, size):
    """(scene, mesh or None) for what `widget` was given, at `size` (int or (width, height)) if given."""
    from ..mesh import Mesh
    from ..renderer import as_scene
    from ..scene import Scene
    from ..scene.framing import framed_scene_dict
    from ..scene.values import MESH_EXTENSIONS

    w = h = None
    if size is not None:
        w, h = (size, size) if isinstance(size, int) else size
    mesh = None
    if isinstance(scene_or_mesh, Mesh):  # framed by its bounding box; the scene's own mesh is not drawn
        mesh = scene_or_mesh
        scene = Scene.from_dict({**framed_scene_dict("-", w or 512, h or 512, mesh.bounds()),
                                 "mesh": {"primitive": "sphere"}})
    elif isinstance(scene_or_mesh, (str, Path)) and Path(scene_or_mesh).suffix.lower() in MESH_EXTENSIONS:
        from ..mesh import load_mesh_file

        mesh = load_mesh_file(Path(scene_or_mesh))  # MeshError names the file
        scene = Scene.from_dict(framed_scene_dict(Path(scene_or_mesh).resolve(), w or 512, h or 512,
                                                  mesh.bounds()))
        mesh = None  # the scene names the file: the renderer loads it as any scene's mesh
    else:
        scene = as_scene(scene_or_mesh)
    if w is not None:
        scene = scene.with_image_size(w, h)
    return scene, mesh


class ViewerWidget(anywidget.AnyWidget):
    """The viewer as a notebook widget; make one with `shadelab.widget`."""

    _esm = (STATIC / "viewer.js").read_text(encoding="utf-8") + "\n" + \
        (STATIC / "widget.js").read_text(encoding="utf-8")
    _css = (STATIC / "viewer.css").read_text(encoding="utf-8")

    method = traitlets.Unicode("phong", help="the method shown (left of the split line)").tag(sync=True)
    split = traitlets.Unicode("", help="the method right of the split line ('': no split)").tag(sync=True)
    view = traitlets.Unicode("shaded", help="shaded | error | angle (against phong)").tag(sync=True)
    azimuth = traitlets.Float(0.0, help="degrees about the vertical axis, from the scene's camera").tag(sync=True)
    elevation = traitlets.Float(0.0, help="degrees up from the scene's camera").tag(sync=True)
    distance = traitlets.Float(1.0, help="eye to target, in scene units").tag(sync=True)
    width = traitlets.Int(512, help="image width in pixels").tag(sync=True)
    height = traitlets.Int(512, help="image height in pixels").tag(sync=True)
    _methods = traitlets.List().tag(sync=True)     # the registry's rows the selector offers
    _scene = traitlets.Dict().tag(sync=True)       # viewer.stream.client_info
    _colorbars = traitlets.Dict().tag(sync=True)   # error view -> its colour bar as a data URL

    def __init__(self, source: FrameSource, methods: list[dict], method: str, **kwargs):
        self._source = source
        self._counter = OpsCounter(scene_vectors(source.scene))
        self._from_front = False
        self._front_asked = False  # the front end's first request has come
        self._python_set = False   # Python set a view trait before it did
        self._overridden: set = set()  # ids of front-end requests answered with Python's values instead
        self._ids = itertools.count(1)
        self._closed = False
        self._colorbars_asked = False
        info = client_info(source, self._counter)
        super().__init__(method=method, width=info["width"], height=info["height"], distance=info["distance"],
                         _methods=methods, _scene=info, **kwargs)
        self._loop = _loop()
        self._stream: FrameStream = asyncio.run_coroutine_threadsafe(self._make_stream(), self._loop).result()
        self.on_msg(self._on_custom)
        self.observe(self._on_view_change, names=list(VIEW_TRAITS))
        # load the kernels now, while the front end shows the widget: its first request then only renders
        source.executor.submit(self._warm, parse_view(self._request()))

    async def _make_stream(self) -> FrameStream:
        stream = FrameStream(self._source, self._counter, self._send_frame)
        self._task = asyncio.get_running_loop().create_task(stream.run())
        return stream

    def _warm(self, req) -> None:
        try:
            self._source.render(req)
        except Exception:  # noqa: BLE001 - the front end's own first request reports it
            pass

    def _make_colorbars(self) -> None:
        """The error views' colour bars, made after the first frame has gone: they import matplotlib (half a
        second on 2 cores), which the first frame need not wait for."""
        self._colorbars = {v: "data:image/png;base64," + base64.b64encode(colorbar_png(v)).decode()
                           for v in CMAPS}

    async def _send_frame(self, message: dict, image: bytes | None) -> None:
        """One message to the front end: a frame's stats with its image as a binary buffer."""
        self.send(message, buffers=None if image is None else [image])
        if not self._colorbars_asked and message.get("type") in ("frame", "error"):
            self._colorbars_asked = True
            self._source.executor.submit(self._make_colorbars)

    # ------------------------------------------------------------------ the front end's messages

    def _on_custom(self, _, content, buffers) -> None:
        if not isinstance(content, dict) or self._closed:
            return
        if content.get("type") == "request":
            self._loop.call_soon_threadsafe(self._stream.submit, self._first_wins(content.get("request")))
        elif content.get("type") == "saved" and isinstance(content.get("view"), dict):
            if content.get("id") is not None and content["id"] in self._overridden:
                return  # the echo of a request answered with Python's values: its own are stale
            self._saved(content["view"])

    def _first_wins(self, req):
        """The front end's first request, with the view traits Python set before it came (Run All: the
        cell after the widget's sets them while the page is still loading; the kernel's frame for them
        reached no page, and the page's first request carries the traits it was created with). Other
        requests as they are."""
        if self._front_asked or not isinstance(req, dict):
            return req
        self._front_asked = True
        if not self._python_set:
            return req
        self._overridden.add(req.get("id"))
        req = {**req, **self._request()}
        if not self.split:
            req.pop("split", None)
        return req

    def _saved(self, view: dict) -> None:
        """The view the user chose, once drawn, into the traits: no frame is sent back, and the values are
        not synced back either (ipywidgets' property lock, as for state a front end sets), so a stale
        echo cannot reset the controls or race a newer value the way a model sync from the page can."""
        values = {k: view[k] for k in SAVED_TRAITS if k in view}
        self._from_front = True
        try:
            req = {**self._request(), **values}
            if not req.get("split"):
                req.pop("split", None)
            parse_view(req, max_distance=self._source.far)  # all or nothing: a bad one changes no trait
            with self._lock_property(**values), self.hold_trait_notifications():
                for k, v in values.items():
                    setattr(self, k, v)
        except (ValueError, traitlets.TraitError):  # not what the page sends: the traits stay as they were
            pass
        finally:
            self._from_front = False

    # ------------------------------------------------------------------ Python's side

    @traitlets.validate("method")
    def _valid_method(self, proposal):
        return str(parse_method(proposal["value"]))  # MethodSpecError names the method or parameter

    @traitlets.validate("split")
    def _valid_split(self, proposal):
        return str(parse_method(proposal["value"])) if proposal["value"] else ""

    @traitlets.validate("view", "width", "height", "azimuth", "elevation", "distance")
    def _valid_view_key(self, proposal):
        name = proposal["trait"].name
        parse_view({name: proposal["value"]}, max_distance=self._source.far)  # RequestError names the key
        return proposal["value"]

    def _request(self) -> dict:
        req = {k: getattr(self, k) for k in VIEW_TRAITS if k != "split"}
        if self.split:
            req["split"] = self.split
        return req

    def _on_view_change(self, change) -> None:
        if self._from_front or self._closed:
            return
        self._python_set = True
        req = {**self._request(), "id": f"py{next(self._ids)}"}
        self._loop.call_soon_threadsafe(self._stream.submit, req)

    @property
    def frame(self):
        """The current view's method at the current camera and size, as a `shadelab.Frame`."""
        return self._source.frame(parse_view(self._request(), max_distance=self._source.far))

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._loop.call_soon_threadsafe(self._stream.close)
            self._loop.call_soon_threadsafe(self._task.cancel)
            self._counter.close()
            self._source.close()
        super().close()


def widget(scene_or_mesh=None, methods=None, size=None, *, method: str | None = None,
           threads: int | None = None) -> ViewerWidget:
    """A live comparison widget for a scene (Scene, dict, scene file, None: the default teapot) or a mesh
    (a Mesh or a mesh file, framed by its bounding box).

    methods: the methods the selector offers, by name or spec (default: every registered one); the first
             is shown first unless `method` says otherwise;
    size:    the image size, an int or (width, height) (default: the scene's);
    threads: render threads (default: all cores).
    """
    rows = {m["name"]: m for m in methods_table()}
    if isinstance(methods, str):
        methods = [methods]
    specs = [parse_method(m) for m in methods] if methods else []  # MethodSpecError for a bad one
    names = list(dict.fromkeys(s.info.name for s in specs)) or list(rows)
    first = str(parse_method(method)) if method else str(specs[0]) if specs else "phong"
    if parse_method(first).info.name not in names:
        names.insert(0, parse_method(first).info.name)
    scene, mesh = _scene_and_mesh(scene_or_mesh, size)
    return ViewerWidget(FrameSource(scene, threads=threads, mesh=mesh), [rows[n] for n in names], first)
