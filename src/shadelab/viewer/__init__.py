"""`shadelab view`: a local web server that renders the scene live for a page in the browser.

Modules: `request` (a view request, checked), `frames` (one Renderer, views drawn into reused buffers),
`encode` (images and the error maps' colours), `opcounts` (operations per pixel, counted off the render
path), `stream` (one client's requests and frames, whatever carries them), `socket` (the WebSocket
protocol), `app` (the Starlette app), `widget` (the notebook widget: the same stream over a widget's comm);
`static/` holds the page.

    from shadelab.viewer import FrameSource, create_app
    app = create_app(FrameSource(shadelab.default_scene()))     # an ASGI app; `shadelab view` serves it

Names load on first use, so the notebook widget does not import the web server.
"""
_LAZY = {"create_app": "app", "FrameSource": "frames", "RequestError": "request", "ViewRequest": "request",
         "parse_view": "request"}


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module 'shadelab.viewer' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)


__all__ = ["FrameSource", "RequestError", "ViewRequest", "create_app", "parse_view"]
