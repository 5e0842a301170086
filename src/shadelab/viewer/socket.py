"""The viewer's WebSocket: view requests in as JSON, frames out as a JSON stats message and a binary image.

Protocol (one socket per page):
  client -> server  text: a JSON object of view parameters (`viewer.request`), e.g.
                    {"id": 7, "method": "binary:k=2", "azimuth": 30, "view": "error", "split": "phong"}
  server -> client  per frame: text {"type": "frame", "id", "slot", "method", "ms", ...stats} and then, at
                    once, binary: the encoded image (two such pairs in split mode, slot "a" then "b");
                    text {"type": "ops", "method", "span_px", "per_px", "by_op", ...} when an operation
                    count that a frame lacked is ready;
                    text {"type": "error", "error": "...", "param": "width" | null, "id"} for a request
                    that is malformed or cannot be drawn; the socket stays open and the next request works.
Latest request wins: requests that arrive while a frame renders replace each other, and only the newest is
drawn next (its stats say how many were `replaced`); nothing queues up.
"""
from __future__ import annotations

import asyncio
import json
import logging
import time
from urllib.parse import urlsplit

from starlette.websockets import WebSocket, WebSocketDisconnect

from ..errors import ShadelabError
from ..jsonutil import to_jsonable
from .encode import encode
from .frames import FrameSource, ViewFrame
from .opcounts import OpsCounter
from .request import RequestError, ViewRequest, parse_view

log = logging.getLogger(__name__)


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


def origin_allowed(ws: WebSocket) -> bool:
    """A page may only open the socket from the viewer's own origin (or a client that sends no Origin), so
    another site open in the same browser cannot drive the local server."""
    origin = ws.headers.get("origin")
    return origin is None or urlsplit(origin).netloc == ws.headers.get("host")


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


class ViewerSocket:
    """One page's socket: a receiving loop that checks requests into the mailbox, a rendering loop that
    draws the newest, and the sends of both serialised (a frame's stats and image go out together)."""

    def __init__(self, ws: WebSocket, source: FrameSource, counter: OpsCounter):
        self.ws, self.source, self.counter = ws, source, counter
        self.latest = _Latest()
        self.send_lock = asyncio.Lock()
        self.waiting: set = set()  # ops counts this socket will send when they are ready
        self.tasks: set[asyncio.Task] = set()
        self.closed = False

    async def run(self) -> None:
        if not origin_allowed(self.ws):
            await self.ws.close(code=1008)
            return
        await self.ws.accept()
        loops = [asyncio.create_task(self._receive_loop()), asyncio.create_task(self._render_loop())]
        try:
            done, _ = await asyncio.wait(loops, return_when=asyncio.FIRST_COMPLETED)
            for t in done:  # the receiving loop ends when the page goes; the rendering loop never should
                if not t.cancelled() and t.exception() and not isinstance(t.exception(), WebSocketDisconnect):
                    log.error("viewer: socket loop failed", exc_info=t.exception())
        finally:
            self.closed = True
            for t in (*loops, *self.tasks):
                t.cancel()

    async def _send(self, *messages) -> None:
        """Send the messages back to back; once the page has gone, nothing (the loops then end)."""
        async with self.send_lock:
            try:
                for m in messages:
                    if self.closed:
                        return
                    if isinstance(m, bytes):
                        await self.ws.send_bytes(m)
                    else:
                        await self.ws.send_text(json.dumps(m))
            except (WebSocketDisconnect, RuntimeError, OSError):  # the page left while we sent
                self.closed = True

    async def _receive_loop(self) -> None:
        while not self.closed:
            msg = await self.ws.receive()
            if msg["type"] == "websocket.disconnect":
                return
            text, data = msg.get("text"), None
            try:
                if text is None:
                    raise RequestError(None, "expected a text message holding a JSON object of view parameters")
                try:
                    data = json.loads(text)
                except json.JSONDecodeError as exc:
                    raise RequestError(None, f"malformed JSON: {exc}") from None
                self.latest.put(parse_view(data, max_distance=self.source.far))
            except RequestError as exc:
                await self._send(error_message(exc, data.get("id") if isinstance(data, dict) else None))

    async def _render_loop(self) -> None:
        while not self.closed:
            req, replaced = await self.latest.take()
            try:
                frames = await render_encoded(self.source, req)
            except Exception as exc:  # noqa: BLE001 - bad input or a bug, the server stays up: the page says
                await self._send(error_message(exc, req.id))
                continue
            for vf, data, encode_ms in frames:
                spec = req.methods[0 if vf.slot == "a" else 1]
                span, ops, fut = self.counter.lookup(spec, vf.stats)
                await self._send(frame_message(req, vf, data, encode_ms, span, ops, replaced), data)
                if ops is None and fut not in self.waiting:
                    self._send_ops_when_counted(fut)

    def _send_ops_when_counted(self, fut) -> None:
        """Send the count in `fut` to this page when it is ready (the count is shared: never cancelled)."""
        loop = asyncio.get_running_loop()

        def counted(f):  # in the counting thread
            try:
                loop.call_soon_threadsafe(self._ops_ready, f)
            except RuntimeError:  # the event loop has closed: the page is long gone
                pass

        self.waiting.add(fut)
        fut.add_done_callback(counted)

    def _ops_ready(self, fut) -> None:
        self.waiting.discard(fut)
        if self.closed or fut.cancelled():
            return
        task = asyncio.create_task(self._send(to_jsonable({"type": "ops", **fut.result()})))
        self.tasks.add(task)
        task.add_done_callback(self.tasks.discard)
