"""The `shadelab` command line: one typer app, one module per command group.

Bad input (scene, mesh, method spec, sizes) prints one line to stderr and exits 2, never a traceback.
"""
from __future__ import annotations

import sys

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Render triangle meshes in software and compare shading methods.")


def fail(message: str, code: int = 2):
    """Print one line to stderr and exit (used for every bad-input error)."""
    typer.echo(f"shadelab: error: {message}", err=True)
    raise typer.Exit(code)


def _register():
    from . import render  # noqa: F401  (registers render, methods, scene)
    for name in ("ops", "bench", "compare"):
        try:
            __import__(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:  # a command group not installed in this build
            if exc.name != f"{__name__}.{name}":
                raise


def main():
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
    sys.exit(2)


if __name__ == "__main__":
    sys.exit(main())
