"""One client's stream of frames, whatever carries it: the viewer's WebSocket and the notebook widget's comm.

A client sends view requests (`viewer.request`: a JSON object of keys); `FrameStream.submit` checks each into
a one-request mailbox, and the stream's render loop draws the newest in the source's render thread, then
hands `send` a stats message with the encoded image, or an error message naming the parameter (the stream
goes on). Latest request wins: requests that arrive while a frame renders replace each other and only the
newest is drawn next (its stats say how many were `replaced`); nothing queues up. Operation counts a frame
lacked follow in an "ops" message when they are ready. The transport only moves messages: `send(message,
image)` is awaited with image None for messages that carry none.
"""
from __future__ import annotations

import asyncio
import logging
import time
from typing import Awaitable, Callable

from ..errors import ShadelabError
from ..jsonutil import to_jsonable
from .encode import CMAPS, encode
from .frames import REFERENCE, FrameSource, ViewFrame
from .opcounts import OpsCounter
from .request import DEFAULT_SCALE, FORMATS, MAX_SIDE, VIEWS, RequestError, ViewRequest, parse_view

log = logging.getLogger(__name__)

Send = Callable[[dict, "bytes | None"], Awaitable[None]]


def client_info(source: FrameSource, counter: OpsCounter) -> dict:
    """What a client starts from: the scene's own view (size, distance, far plane) and the request limits."""
    return {**source.info(), "max_side": MAX_SIDE, "views": list(VIEWS), "formats": list(FORMATS),
            "reference": REFERENCE, "references": source.references, "default_scale": DEFAULT_SCALE,
            "cmaps": CMAPS, "ops_vectors": counter.vectors}


def encoded_frames(source: FrameSource, req: ViewRequest) -> list[tuple[ViewFrame, bytes, float]]:
    """The request's frames rendered and encoded: (frame, image bytes, encode ms) each (blocking)."""
    t_start = time.perf_counter()
    out = []
    for vf in source.render(req):
        t0 = time.perf_counter()
        data = encode(vf.image, req.format)
        out.append((vf, data, (time.perf_counter() - t0) * 1e3))
    for vf, _, _ in out:
        vf.server_ms = (time.perf_counter() - t_start) * 1e3
    return out


async def render_encoded(source: FrameSource, req: ViewRequest) -> list[tuple[ViewFrame, bytes, float]]:
    """`encoded_frames` in the source's render thread, awaited."""
    return await asyncio.get_running_loop().run_in_executor(source.executor, encoded_frames, source, req)


def frame_message(req: ViewRequest, vf: ViewFrame, data: bytes, encode_ms: float, span: int,
                  ops: dict | None, replaced: int = 0) -> dict:
    """The stats message that goes with a frame's image (`ops` None: its count of `span`-pixel spans is
    not ready yet)."""
    s = vf.stats
    return to_jsonable({
        "type": "frame", "id": req.id, "slot": vf.slot, "method": vf.method, "view": req.view,
        "format": req.format, "width": s.width, "height": s.height, "ms": vf.render_ms,
        "reference_ms": vf.reference_ms, "encode_ms": encode_ms,
        "server_ms": vf.server_ms, "bytes": len(data), "triangles": s.triangles,
        "triangles_drawn": s.triangles_drawn, "pixels_shaded": s.pixels_shaded, "threads": s.threads,
        "method_ns_per_px": s.method_ns_per_px, "raster_ns_per_px": s.raster_ns_per_px,
        "ops": ops, "ops_span_px": span, "scale": vf.scale, "note": vf.note, "replaced": replaced,
        "frames": len(req.methods)})


def error_message(exc: BaseException, rid=None) -> dict:
    """{"type": "error", "error": one line, "param": the parameter at fault or None, "id": the request's}.

    Bad input (ShadelabError) says what it is; running out of memory and anything unexpected (logged
    with its traceback) get a line of their own."""
    if isinstance(exc, MemoryError):
        text = "out of memory: ask for a smaller image"
    elif not isinstance(exc, ShadelabError):
        log.error("viewer: a frame failed", exc_info=exc)
        text = f"internal error: {type(exc).__name__}: {exc}"
    else:
        text = str(exc)
    return {"type": "error", "error": text.splitlines()[0] if text else type(exc).__name__,
            "param": getattr(exc, "param", None), "id": rid}


class _Latest:
    """A one-request mailbox: `put` replaces what is there, `take` waits for a request and empties it."""

    def __init__(self):
        self._req: ViewRequest | None = None
        self._event = asyncio.Event()
        self.replaced = 0

    def put(self, req: ViewRequest) -> None:
        if self._req is not None:
            self.replaced += 1
        self._req = req
        self._event.set()

    async def take(self) -> tuple[ViewRequest, int]:
        await self._event.wait()
        self._event.clear()
        req, self._req = self._req, None
        replaced, self.replaced = self.replaced, 0
        return req, replaced


class FrameStream:
    """One client's requests and frames. Call `submit` and `run` on one event loop; `send` is awaited there,
    one message at a time (a frame's stats and image go out together)."""

    def __init__(self, source: FrameSource, counter: OpsCounter, send: Send):
        self.source, self.counter, self._send_raw = source, counter, send
        self.latest = _Latest()
        self.send_lock = asyncio.Lock()
        self.waiting: set = set()  # ops counts this client is sent when they are ready
        self.tasks: set[asyncio.Task] = set()
        self.closed = False

    def submit(self, data) -> None:
        """Check a request (a mapping of view keys) into the mailbox; a bad one is answered with an error
        message naming the parameter."""
        try:
            self.latest.put(parse_view(data, max_distance=self.source.far))
        except RequestError as exc:
            self.reply(error_message(exc, data.get("id") if isinstance(data, dict) else None))

    def reply(self, message: dict) -> None:
        """Send a message that carries no image, soon (from the loop's thread)."""
        task = asyncio.get_running_loop().create_task(self.send(message))
        self.tasks.add(task)
        task.add_done_callback(self.tasks.discard)

    async def send(self, message: dict, image: bytes | None = None) -> None:
        async with self.send_lock:
            if not self.closed:
                await self._send_raw(message, image)

    async def run(self) -> None:
        """Draw the newest request, send its frames, repeat, until `close`."""
        while not self.closed:
            req, replaced = await self.latest.take()
            try:
                frames = await render_encoded(self.source, req)
            except Exception as exc:  # noqa: BLE001 - bad input or a bug, the stream goes on: the client says
                await self.send(error_message(exc, req.id))
                continue
            for vf, data, encode_ms in frames:
                spec = req.methods[0 if vf.slot == "a" else 1]
                span, ops, fut = self.counter.lookup(spec, vf.stats)
                await self.send(frame_message(req, vf, data, encode_ms, span, ops, replaced), data)
                if ops is None and fut not in self.waiting:
                    self._send_ops_when_counted(fut)

    def close(self) -> None:
        self.closed = True
        for t in list(self.tasks):
            t.cancel()

    def _send_ops_when_counted(self, fut) -> None:
        """Send the count in `fut` to this client when it is ready (the count is shared: never cancelled)."""
        loop = asyncio.get_running_loop()

        def counted(f):  # in the counting thread
            try:
                loop.call_soon_threadsafe(self._ops_ready, f)
            except RuntimeError:  # the event loop has closed: the client is long gone
                pass

        self.waiting.add(fut)
        fut.add_done_callback(counted)

    def _ops_ready(self, fut) -> None:
        self.waiting.discard(fut)
        if self.closed or fut.cancelled():
            return
        self.reply(to_jsonable({"type": "ops", **fut.result()}))
