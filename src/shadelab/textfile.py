"""Reading a user's text file (scene JSON, OBJ): UTF-8 with or without a byte-order mark, anything else named.

Editors on Windows write a UTF-8 BOM or save as UTF-16; Python's own errors for those ("Unexpected UTF-8
BOM (decode using utf-8-sig)", a raw codec error) speak to programmers. Here a BOM is skipped and any
other encoding is an error that says what the file is and what to do.
"""
from __future__ import annotations

from pathlib import Path

from .errors import ShadelabError

#: Byte-order marks of encodings that are not UTF-8 (longest first: UTF-32 LE starts like UTF-16 LE).
_OTHER_BOMS = ((b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"),
               (b"\xff\xfe", "UTF-16"), (b"\xfe\xff", "UTF-16"))
_UTF8_BOM = b"\xef\xbb\xbf"


def foreign_encoding(data: bytes) -> str | None:
    """"UTF-16" or "UTF-32" when `data` starts with that encoding's byte-order mark, else None."""
    return next((enc for bom, enc in _OTHER_BOMS if data.startswith(bom)), None)


def encoding_message(enc: str) -> str:
    return f"the file is {enc} text (it starts with a {enc} byte-order mark); save it as UTF-8"


def decode_text(data: bytes, name: str, error: type[ShadelabError] = ShadelabError, strict: bool = True) -> str:
    """`data` as text: UTF-8, a leading BOM dropped. UTF-16/32 (by BOM, or by NUL bytes) raise `error`
    naming `name` and the encoding; other bytes that are not UTF-8 raise it too when `strict`, else they
    become U+FFFD (for formats whose only non-ASCII text is comments and names)."""
    enc = foreign_encoding(data)
    if enc is not None:
        raise error(f"{name}: {encoding_message(enc)}")
    if data.startswith(_UTF8_BOM):
        data = data[len(_UTF8_BOM):]
    if b"\x00" in data[:4096]:
        raise error(f"{name}: the file has NUL bytes: it is binary or UTF-16/32 text without a byte-order "
                    f"mark, not UTF-8 text")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        if not strict:
            return data.decode("utf-8", errors="replace")
        line = data.count(b"\n", 0, e.start) + 1
        raise error(f"{name}: not UTF-8 text (byte 0x{data[e.start]:02x} on line {line}); save it as UTF-8"
                    ) from None


def read_text(path: str | Path, error: type[ShadelabError] = ShadelabError, what: str = "file",
              strict: bool = True) -> str:
    """The text of the file at `path` (see `decode_text`); a missing or unreadable file raises `error`
    naming the path."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise error(f"{p}: {what} not found") from None
    except IsADirectoryError:
        raise error(f"{p}: is a directory, not a {what}") from None
    except OSError as e:
        raise error(f"{p}: cannot read {what}: {e.strerror or e}") from None
    return decode_text(data, str(p), error, strict)
