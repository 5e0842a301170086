"""The viewer's WebSocket: view requests in as JSON, frames out as a JSON stats message and a binary image.
The stream itself (checking, latest request wins, stats, op counts) is `viewer.stream`'s, shared with the
notebook widget; this module carries its messages over a WebSocket.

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
from urllib.parse import urlsplit

from starlette.websockets import WebSocket, WebSocketDisconnect

from .frames import FrameSource
from .opcounts import OpsCounter
from .request import RequestError
from .stream import FrameStream, error_message, render_encoded  # noqa: F401 - app.py's names

log = logging.getLogger(__name__)


def origin_allowed(ws: WebSocket) -> bool:
    """A page may only open the socket from the viewer's own origin (or a client that sends no Origin), so
    another site open in the same browser cannot drive the local server."""
    origin = ws.headers.get("origin")
    return origin is None or urlsplit(origin).netloc == ws.headers.get("host")


class ViewerSocket:
    """One page's socket: a receiving loop that hands requests to the page's `FrameStream`, whose rendering
    loop draws the newest; a frame goes out as its stats (text) and then its image (binary)."""

    def __init__(self, ws: WebSocket, source: FrameSource, counter: OpsCounter):
        self.ws, self.source, self.counter = ws, source, counter
        self.stream = FrameStream(source, counter, self._send)

    async def run(self) -> None:
        if not origin_allowed(self.ws):
            await self.ws.close(code=1008)
            return
        await self.ws.accept()
        loops = [asyncio.create_task(self._receive_loop()), asyncio.create_task(self.stream.run())]
        try:
            done, _ = await asyncio.wait(loops, return_when=asyncio.FIRST_COMPLETED)
            for t in done:  # the receiving loop ends when the page goes; the rendering loop never should
                if not t.cancelled() and t.exception() and not isinstance(t.exception(), WebSocketDisconnect):
                    log.error("viewer: socket loop failed", exc_info=t.exception())
        finally:
            self.stream.close()
            for t in loops:
                t.cancel()

    async def _send(self, message: dict, image: bytes | None) -> None:
        """The message, then its image; once the page has gone, nothing (the loops then end)."""
        try:
            await self.ws.send_text(json.dumps(message))
            if image is not None and not self.stream.closed:
                await self.ws.send_bytes(image)
        except (WebSocketDisconnect, RuntimeError, OSError):  # the page left while we sent
            self.stream.closed = True

    async def _receive_loop(self) -> None:
        while not self.stream.closed:
            msg = await self.ws.receive()
            if msg["type"] == "websocket.disconnect":
                return
            text = msg.get("text")
            if text is None:
                self.stream.reply(error_message(RequestError(
                    None, "expected a text message holding a JSON object of view parameters")))
                continue
            try:
                data = json.loads(text)
            except json.JSONDecodeError as exc:
                self.stream.reply(error_message(RequestError(None, f"malformed JSON: {exc}")))
                continue
            self.stream.submit(data)
