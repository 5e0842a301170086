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
    (ShadelabError) and usage errors (unknown option, bad value) exit 2, Ctrl-C exits 130.

    Ctrl-C (SIGINT) ends the process at once, whatever it is doing (`_interrupted`): a KeyboardInterrupt
    raised inside numba's first compile could leave its state half-made (a 75-line traceback ending "no
    compiled object yet for <Library ...>") or be swallowed by a ctypes callback (the render ran on). The
    kernel cache stays usable (numba writes each file under a temporary name and renames it, data before
    index) and outputs are renamed into place when whole (`shadelab.atomic`). Commands that stop
    gracefully on Ctrl-C (`sweep` writes its finished rows) put Python's handler back for their run."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():  # signals reach the main thread only
        return _main(args)
    previous = signal.signal(signal.SIGINT, _interrupted)
    try:
        return _main(args)
    finally:
        signal.signal(signal.SIGINT, previous)


def _interrupted(signum, frame) -> None:
    """The command line's SIGINT handler: remove the outputs being written, say "interrupted" in one line,
    exit 130 now (os._exit: no Python code that the interrupt caught half-way runs again)."""
    import os
    import sys

    from ..atomic import remove_pending

    remove_pending()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:  # noqa: BLE001 - the interrupt may have come inside a write to it
            pass
    line = "shadelab: interrupted\n"
    try:
        if sys.stderr.isatty():  # a spinner may be on the line, its cursor hidden
            line = "\r\x1b[2K\x1b[?25h" + line
    except Exception:  # noqa: BLE001
        pass
    try:
        os.write(2, line.encode())
    finally:
        os._exit(130)


def _main(args: list[str] | None) -> int:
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
