"""The `shadelab` command line: one typer app (`cli.app`), one module per command group.

Bad input (scene, mesh, method spec, sizes, output paths) prints one line to stderr and exits 2, never a
traceback.
"""
from __future__ import annotations

import typer

from .app import app, fail

#: The command modules, imported for their @command registrations.
COMMANDS = ("render", "compare", "animate", "view", "sweep", "ops", "bench", "compile")


def register_commands() -> None:
    """Import every command module, so `app` has all its commands (what `main` runs; tests that drive `app`
    with typer's runner call it too)."""
    import importlib

    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}")


def main(args: list[str] | None = None) -> int:
    """Run the command line; returns the exit status. Every failure is one line on stderr: bad input
    (ShadelabError) and usage errors (unknown option, bad value) exit 2, Ctrl-C exits 130."""
    import sys
    import warnings

    from ..errors import ShadelabError

    warnings.showwarning = _one_line_warning  # first: importing the commands may warn (the kernel cache)
    register_commands()
    # typer raises click's exceptions (its own copy of click since typer 0.24): find them from typer's
    usage_error = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "UsageError")
    no_args = getattr(sys.modules[usage_error.__module__], "NoArgsIsHelpError", ())
    try:
        status = app(args=args, standalone_mode=False)
    except ShadelabError as exc:
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    except MemoryError:
        message = "out of memory: try a smaller image or mesh"
    except usage_error as exc:
        if isinstance(exc, no_args):
            exc.show()  # `shadelab` alone prints the help
            return exc.exit_code
        where = exc.ctx.command_path if exc.ctx is not None else "shadelab"
        message = f"{' '.join(exc.format_message().split()).rstrip('.')} (see '{where} --help')"
    except typer.Abort:
        typer.echo("shadelab: interrupted", err=True)
        return 130
    else:
        return status if isinstance(status, int) and not isinstance(status, bool) else 0
    typer.echo(f"shadelab: error: {message}", err=True)
    return 2


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """`warnings.showwarning` for the command line: one line on stderr, without the source line."""
    from ..errors import ShadelabWarning

    text = " ".join(str(message).split())
    kind = "" if issubclass(category, ShadelabWarning) else f"{category.__name__}: "
    typer.echo(f"shadelab: warning: {kind}{text}", err=True)


__all__ = ["COMMANDS", "app", "fail", "main", "register_commands"]
