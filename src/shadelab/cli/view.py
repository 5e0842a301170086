"""`shadelab view`: serve the live viewer for one scene on a local port and open it in the browser."""
from __future__ import annotations

import errno
import ipaddress
import socket
from pathlib import Path
from typing import Optional

import typer

from .app import command, fail
from .render import load_cli_input


def listen(host: str, port: int) -> socket.socket:
    """A listening TCP socket on host:port (port 0: a free one); a bad host or a busy port fails in one
    line. Bound here rather than by uvicorn so that errors are ours and the URL names the real port."""
    if not 0 <= port <= 65535:
        fail(f"--port: must be in 0..65535, got {port}")
    try:
        family, kind, proto, _, addr = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM,
                                                          flags=socket.AI_PASSIVE)[0]
    except (socket.gaierror, UnicodeError) as exc:
        fail(f"--host {host}: not an address of this machine ({getattr(exc, 'strerror', None) or exc})")
    sock = socket.socket(family, kind, proto)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(addr)
        sock.listen(128)
    except OSError as exc:
        sock.close()
        if exc.errno == errno.EADDRNOTAVAIL:
            fail(f"--host {host}: not an address of this machine ({exc.strerror})")
        fail(f"--port {port}: cannot listen on {host} port {port}: {exc.strerror or exc}")
    return sock


def page_url(sock: socket.socket) -> tuple[str, bool]:
    """The URL a browser on this machine opens for `sock`, and whether the socket is loopback-only."""
    addr, port = sock.getsockname()[:2]
    ip = ipaddress.ip_address(addr.split("%")[0])
    shown = ("127.0.0.1" if ip.version == 4 else "[::1]") if ip.is_unspecified else \
        (f"[{addr}]" if ip.version == 6 else addr)
    return f"http://{shown}:{port}/", ip.is_loopback


def default_threads() -> int:
    """All cores but one. The viewer encodes, serves and (usually) runs the browser on the same machine, and
    the renderer's parallel kernels slow down several times over when one of their threads has to wait
    for a busy core (on the 2-core development VM, with one other process running, the default scene took
    95 ms a frame on 2 threads against 10 ms on one: the "render" line of `benchmarks/viewer_fps.py
    --threads 2` and `--threads 1`)."""
    import os

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, cores - 1)


def _first_frame(source) -> None:
    from ..viewer.request import parse_view

    try:
        source.render(parse_view({}))
    except Exception as exc:  # noqa: BLE001 - the page's own first request reports it
        typer.echo(f"shadelab view: the first frame failed: {str(exc).splitlines()[0] if str(exc) else exc!r}",
                   err=True)


@command()
def view(
    scene: Optional[Path] = typer.Argument(None, help="Scene JSON file (default: the built-in teapot), or a mesh "
                                                      "file, framed automatically. Fixed for the server's life: "
                                                      "the page cannot name a file."),
    host: str = typer.Option("127.0.0.1", "--host", help="Address to listen on (default: this machine only)."),
    port: int = typer.Option(8765, "--port", help="Port to listen on (0: any free port)."),
    no_browser: bool = typer.Option(False, "--no-browser", help="Do not open the page in a browser."),
    threads: Optional[int] = typer.Option(None, "--threads", help="Render threads (default: all cores but one: "
                                                                  "the encoder, the server and the browser "
                                                                  "need one)."),
):
    """Compare methods live in the browser: orbit the scene's mesh, switch methods, error views, split."""
    import webbrowser

    import uvicorn

    from ..viewer import FrameSource, create_app
    from ..viewer.app import LOOPBACK_HOSTS

    from ..threads import thread_count

    if threads is None:
        threads = default_threads()
    with thread_count(threads):  # a bad --threads stops here, not at the first frame
        pass
    sc, mesh, note = load_cli_input(scene, None, None)  # so do bad scenes and meshes
    source = FrameSource(sc, threads=threads, mesh=mesh)
    sock = listen(host, port)
    url, loopback = page_url(sock)
    if not loopback:
        typer.echo(f"shadelab view: warning: listening on {host}: anyone who can reach this machine on that "
                   f"network can use the viewer (it serves only its page and frames of this scene)", err=True)
    from ..compiling import cache_remark, compiled

    if not compiled("phong"):  # the method the page opens with
        typer.echo("first run of this shadelab version: the first frame of each method compiles its kernels "
                   f"(up to a minute on 2 cores; {cache_remark()})", err=True)
    name = scene if scene is not None else "the default scene"
    typer.echo(f"shadelab view: {name} at {url} (Ctrl-C stops it)" + (f" ({note})" if note else ""), err=False)
    # the first frame (kernels loaded or compiled) while the browser starts; requests wait for it
    source.executor.submit(_first_frame, source)
    if not no_browser and not webbrowser.open(url):
        typer.echo(f"shadelab view: note: no browser could be opened here; open {url} yourself", err=True)
    app = create_app(source, allowed_hosts=(*LOOPBACK_HOSTS, host) if loopback else None)
    # frames are already compressed (deflating them again costs a PNG's time); a view request is a few
    # hundred bytes, so a message of more than 64 KiB is refused by the server before it is read
    config = uvicorn.Config(app, log_level="warning", access_log=False, ws_per_message_deflate=False,
                            ws_max_size=65536, lifespan="on")
    try:
        uvicorn.Server(config).run(sockets=[sock])
    finally:
        source.close()
