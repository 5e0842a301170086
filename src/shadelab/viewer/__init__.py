"""`shadelab view`: a local web server that renders the scene live for a page in the browser.

Modules: `request` (a view request, checked), `frames` (one Renderer, views drawn into reused buffers),
`encode` (images and the error maps' colours), `opcounts` (operations per pixel, counted off the render
path), `socket` (the WebSocket protocol), `app` (the Starlette app); `static/` holds the page.

    from shadelab.viewer import FrameSource, create_app
    app = create_app(FrameSource(shadelab.default_scene()))     # an ASGI app; `shadelab view` serves it
"""
from .app import create_app
from .frames import FrameSource
from .request import RequestError, ViewRequest, parse_view

__all__ = ["FrameSource", "RequestError", "ViewRequest", "create_app", "parse_view"]
