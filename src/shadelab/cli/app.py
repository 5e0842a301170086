"""The typer app every command module registers on, and `fail`, the one way a command reports bad input.

Commands register with `@command()` (not `@app.command()`): a ShadelabError raised anywhere inside a command
becomes one line on stderr and exit status 2, whether the app runs as `shadelab` or in a test's CliRunner.
"""
from __future__ import annotations

import functools

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode=None,
                  help="Render triangle meshes in software and compare shading methods.")


def _version(value: bool):
    if value:
        from .. import __version__

        typer.echo(f"shadelab {__version__}")
        raise typer.Exit()


@app.callback()
def _main(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Print shadelab's version and exit.")):
    """Render triangle meshes in software and compare shading methods."""


def fail(message: str, code: int = 2):
    """Print one line to stderr and exit (used for every bad-input error)."""
    first = str(message).splitlines()[0] if str(message) else "error"
    typer.echo(f"shadelab: error: {first}", err=True)
    raise typer.Exit(code)


def command(*args, **kwargs):
    """`app.command(...)`, with bad input (ShadelabError, MemoryError) reported by `fail`."""

    def deco(fn):
        @functools.wraps(fn)
        def wrapper(*a, **kw):
            from ..errors import ShadelabError

            try:
                return fn(*a, **kw)
            except ShadelabError as exc:
                fail(str(exc) or type(exc).__name__)
            except MemoryError:
                fail("out of memory: try a smaller image or mesh")

        return app.command(*args, **kwargs)(wrapper)

    return deco
