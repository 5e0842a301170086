"""File names for a comparison's outputs: one safe, unique stem per method spec."""
from __future__ import annotations

import re

_RESERVED = {"grid", "index", "metrics"}


def safe_name(spec: str, taken: set[str] | None = None) -> str:
    """A file-name stem for a spec: `binary:k=2,tail=exact` -> `binary_k-2_tail-exact`.

    Only [A-Za-z0-9._-] survive; ':' and ',' become '_', '=' becomes '-'. Names already in `taken` (and
    the page's own grid/index/metrics) get a numeric suffix; the chosen name is added to `taken`.
    """
    s = spec.strip().replace("=", "-")
    s = re.sub(r"[:,\s]+", "_", s)
    s = re.sub(r"[^A-Za-z0-9._-]+", "_", s)
    s = re.sub(r"_+", "_", s).strip("._-") or "method"
    s = s[:80]
    taken = set() if taken is None else taken
    base, n = s, 2
    while s.lower() in _RESERVED or s.lower() in {t.lower() for t in taken}:
        s = f"{base}-{n}"
        n += 1
    taken.add(s)
    return s
