"""Output files that appear whole or not at all, even when the command is stopped half-way.

A file is written under a temporary name beside it and renamed onto its own name when complete
(`write_atomic`), so Ctrl-C or a crash never leaves a truncated image. The temporary names being written
are kept in `PENDING`; the command line's Ctrl-C handler, which ends the process at once (`os._exit`),
removes them first (`remove_pending`), so nothing partial is left under any name.
"""
from __future__ import annotations

import os
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator

#: Temporary files being written now (str paths): what `remove_pending` removes.
PENDING: set[str] = set()


@contextmanager
def pending(path: str | Path) -> Iterator[Path]:
    """`path` counted as partial while the block runs (removed by `remove_pending` if the process is
    stopped inside it); the block itself renames or removes it."""
    PENDING.add(str(path))
    try:
        yield Path(path)
    finally:
        PENDING.discard(str(path))


def remove_pending() -> None:
    """Remove every temporary file still being written (for a handler about to end the process)."""
    for p in list(PENDING):
        try:
            os.unlink(p)
        except OSError:
            pass


def temporary_beside(path: Path, suffix: str = "") -> Path:
    """A new empty file in `path`'s folder, hidden, named after it; registered in PENDING (the caller
    renames it onto `path` or removes it, then `PENDING.discard`s it)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}-", suffix=suffix or path.suffix, dir=path.parent)
    PENDING.add(tmp)
    os.close(fd)
    return Path(tmp)


def write_atomic(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call `write(tmp)` to fill a temporary file beside `path`, then rename it onto `path` (its own name
    where `path` is a symbolic link), with the mode of an ordinary new file. Where `path` exists and is not
    a regular file (/dev/stdout, a pipe) `write(path)` writes it directly. On any error nothing is left."""
    p = Path(path)
    try:
        st = os.stat(p)
    except OSError:
        st = None
    if st is not None and not stat.S_ISREG(st.st_mode):
        write(p)
        return p
    target = Path(os.path.realpath(p))
    tmp = temporary_beside(target)
    try:
        write(tmp)
        os.chmod(tmp, st.st_mode & 0o7777 if st is not None else 0o666 & ~_umask())
        os.replace(tmp, target)
    finally:
        PENDING.discard(str(tmp))
        tmp.unlink(missing_ok=True)
    return p


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
