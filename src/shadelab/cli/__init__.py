"""The `shadelab` command line: one typer app (`cli.app`), one module per command group.

Bad input (scene, mesh, method spec, sizes, output paths) prints one line to stderr and exits 2, never a
traceback.
"""
from __future__ import annotations

import typer

from .app import app, fail

#: The command modules, imported for their @command registrations.
COMMANDS = ("render", "compare", "ops", "bench", "view")


def _register() -> None:
    import importlib

    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}")


def main() -> int:
    from ..errors import ShadelabError

    _register()
    try:
        app()
    except ShadelabError as exc:
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    except MemoryError:
        message = "out of memory: try a smaller image or mesh"
    else:
        return 0
    typer.echo(f"shadelab: error: {message}", err=True)
    return 2


__all__ = ["app", "fail", "main"]
