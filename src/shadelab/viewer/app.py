"""The viewer's web app (Starlette): the page, the method registry, single frames over HTTP, the socket.

    GET /                   the page (static HTML, CSS, JS of this package: no CDN, no build step)
    GET /static/<file>      the page's files; nothing outside the package's static folder is served
    GET /api/methods        the method registry, as `shadelab methods --json` prints it
    GET /api/scene          the scene's own view (size, camera distance, far plane) and the request limits
    GET /api/colorbar/<view>.png   the colour map of an error view (error, angle), 256 x 1
    GET /api/frame?...      one frame as an image, its render time in X-Frame-Ms (keys: viewer.request);
                            X-Scale-Max: the error views' colour-bar top, X-Frame-Note: why a view is empty
    WS  /ws                 view requests in, frames out (viewer.socket)

Bad input gets HTTP 400 with {"error": "...", "param": "..."}; the scene is fixed when the app is made and
no request names a file.
"""
from __future__ import annotations

import contextlib
from pathlib import Path

from starlette.applications import Starlette
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket

from ..errors import ShadelabError
from ..spans.registry import methods_table
from .encode import CMAPS, MIME, colorbar_png
from .frames import FrameSource
from .opcounts import OpsCounter, scene_vectors
from .request import RequestError, parse_view
from .socket import ViewerSocket
from .stream import client_info, error_message, render_encoded

STATIC_DIR = Path(__file__).parent / "static"
#: The page loads only its own files; frames arrive as blobs over its own socket.
PAGE_HEADERS = {"Content-Security-Policy": "default-src 'self'; img-src 'self' blob: data:; "
                                           "connect-src 'self'; frame-ancestors 'none'",
                "X-Content-Type-Options": "nosniff", "Cache-Control": "no-cache"}
#: Host names a server bound to the loopback answers to (a page of another site that resolves its own
#: name to 127.0.0.1 is refused: DNS rebinding).
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1", "[::1]")


def _error(exc: BaseException, status: int = 400) -> JSONResponse:
    body = error_message(exc)
    return JSONResponse({"error": body["error"], "param": body["param"]}, status_code=status)


def create_app(source: FrameSource, *, allowed_hosts=None, counter: OpsCounter | None = None) -> Starlette:
    """The viewer app for `source`'s scene. `allowed_hosts`: Host header names to answer (None: any)."""
    counter = counter or OpsCounter(scene_vectors(source.scene))

    async def page(request: Request):
        return FileResponse(STATIC_DIR / "index.html", headers=PAGE_HEADERS)

    async def methods(request: Request):
        return JSONResponse(methods_table())

    async def scene(request: Request):
        return JSONResponse(client_info(source, counter))

    async def colorbar(request: Request):
        view = request.path_params["view"]
        if view not in CMAPS:
            return _error(RequestError("view", f"must be one of {'|'.join(CMAPS)}, got {view!r}"), 404)
        return Response(colorbar_png(view), media_type="image/png")

    async def frame(request: Request):
        try:
            for key in request.query_params:
                if len(request.query_params.getlist(key)) > 1:
                    raise RequestError(key, "given more than once")
            req = parse_view(request.query_params, max_distance=source.far)
            if req.split is not None:
                raise RequestError("split", "one image per HTTP request: ask for each method, or use /ws")
            if req.id is not None:
                raise RequestError("id", "only WebSocket requests carry an id")
            ((vf, data, encode_ms),) = await render_encoded(source, req)
        except ShadelabError as exc:
            return _error(exc)
        except Exception as exc:  # noqa: BLE001 - out of memory, or a bug (logged): the server stays up
            return _error(exc, 503 if isinstance(exc, MemoryError) else 500)
        headers = {"X-Frame-Ms": f"{vf.render_ms:.3f}", "X-Encode-Ms": f"{encode_ms:.3f}",
                   "X-Method-Ns-Per-Px": ("" if vf.stats.method_ns_per_px is None
                                          else f"{vf.stats.method_ns_per_px:.3f}"),
                   "X-Pixels-Shaded": str(vf.stats.pixels_shaded), "Cache-Control": "no-store"}
        if vf.reference_ms is not None:
            headers["X-Reference-Ms"] = f"{vf.reference_ms:.3f}"
        if vf.scale is not None:
            headers["X-Scale-Max"] = f"{vf.scale['vmax']:g}"
        if vf.note:
            headers["X-Frame-Note"] = vf.note
        return Response(data, media_type=MIME[req.format], headers=headers)

    async def socket(ws: WebSocket):
        await ViewerSocket(ws, source, counter).run()

    routes = [
        Route("/", page),
        Route("/api/methods", methods),
        Route("/api/scene", scene),
        Route("/api/colorbar/{view}.png", colorbar),
        Route("/api/frame", frame),
        WebSocketRoute("/ws", socket),
        Mount("/static", StaticFiles(directory=STATIC_DIR), name="static"),
    ]
    middleware = [] if allowed_hosts is None else [Middleware(TrustedHostMiddleware,
                                                              allowed_hosts=list(allowed_hosts))]

    @contextlib.asynccontextmanager
    async def lifespan(app):
        yield
        counter.close()

    app = Starlette(routes=routes, middleware=middleware, lifespan=lifespan)
    app.state.source = source
    app.state.counter = counter
    return app
