"""Terminal tables (rich) that print text as given and fit 80 columns, the width of any pipe.

Three rules keep every table readable there: text is never parsed as rich markup (`[min-max]` and
`shadelab[gl]` stay as written), tables have no outer frame and one space between columns, and the text
that must not be cut (method names) carries spaces where it may wrap: `method_label` writes a spec
without its default parameters, ", " between the others (`parse_method` reads it back).
"""
from __future__ import annotations

import math


def console(stderr: bool = False):
    """A rich Console that prints strings literally (no markup, no emoji codes)."""
    from rich.console import Console

    return Console(stderr=stderr, markup=False, emoji=False)


class TextTable:
    """A table of strings that lays itself out for the console it is printed on (`console.print(t)`):
    each column is at least as wide as its longest word, so text wraps at spaces and no word is cut, and
    where the natural widths do not fit, the widest columns give way first. No outer frame, one space
    between columns (rich's own layout narrows columns evenly and cuts `phong-scalar` to `phong-…`)."""

    def __init__(self, title: str | None = None, caption: str | None = None, show_header: bool = True):
        self.title, self.caption, self.show_header = title, caption, show_header
        self.columns: list[tuple[str, str]] = []
        self.rows: list[tuple[str, ...] | None] = []  # None: a section break

    def add_column(self, header: str, justify: str = "left") -> None:
        self.columns.append((header, justify))

    def add_row(self, *cells) -> None:
        self.rows.append(tuple("" if c is None else str(c) for c in cells))

    def add_section(self) -> None:
        if self.rows and self.rows[-1] is not None:
            self.rows.append(None)

    @property
    def row_count(self) -> int:
        return sum(r is not None for r in self.rows)

    def widths(self, total: int) -> list[int]:
        """Column widths (without padding) for a table at most `total` characters wide, where possible."""
        def longest(texts, split):
            return max((len(w) for t in texts for w in split(t)), default=1)

        cells = [[r[j] for r in self.rows if r is not None and j < len(r)] for j in range(len(self.columns))]
        heads = [[h] for h, _ in self.columns]
        natural = [max(longest(c, str.splitlines), longest(h, str.splitlines)) for c, h in zip(cells, heads)]
        least = [max(longest(c, str.split), longest(h, str.split)) for c, h in zip(cells, heads)]
        widths = list(natural)
        room = total - 3 * (len(widths) - 1)  # one divider and two spaces of padding between columns
        # first headers wrap (down to the widest cell), then cells (down to their longest word)
        for floor in ([max(a, longest(c, str.splitlines)) for a, c in zip(least, cells)], least):
            while sum(widths) > room:
                j = max((k for k in range(len(widths)) if widths[k] > floor[k]), key=lambda k: widths[k],
                        default=None)
                if j is None:
                    break  # even the longest words do not fit: rich cuts, as it must
                widths[j] -= 1
        return widths

    def __rich_console__(self, console, options):
        from rich import box
        from rich.table import Table

        t = Table(title=self.title, caption=self.caption, box=box.SIMPLE_HEAD, show_edge=False, pad_edge=False,
                  padding=(0, 1), show_header=self.show_header)
        for (header, justify), w in zip(self.columns, self.widths(options.max_width)):
            t.add_column(header, justify=justify, width=w)
        for r in self.rows:
            if r is None:
                t.add_section()
            else:
                t.add_row(*r)
        yield t


def table(title: str | None = None, caption: str | None = None, show_header: bool = True) -> TextTable:
    return TextTable(title, caption, show_header)


def method_label(spec: str, keep: tuple[str, ...] = ()) -> str:
    """`binary:k=2,tail=exact,divisor=per-point` -> `binary:k=2, tail=exact`: the first parameter, those
    not at their default and those named in `keep` (`layout`, where a table compares layouts), joined by
    ", " so a narrow column wraps between them; a spec that does not parse is returned as it is."""
    from .errors import MethodSpecError
    from .spans.registry import parse_method

    try:
        s = parse_method(spec)
    except MethodSpecError:
        return spec
    # the first parameter always (`binary:k=2`, `equal-angle:k=0`), the others where not the default (and
    # where they apply: binary's budget only with k=auto)
    given = [f"{p.name}={s.params[p.name]}" for i, p in enumerate(s.info.params)
             if i == 0 or (s.params[p.name] is not None and (s.params[p.name] != p.default or p.name in keep))]
    return s.name + (":" + ", ".join(given) if given else "")


def num(v, signif: int = 3) -> str:
    """A measured number with about `signif` significant digits and no exponent (1,234 / 56.7 / 8.90 /
    0.0123); None as "-"."""
    if v is None:
        return "-"
    v = float(v)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    a = abs(v)
    if a >= 10 ** (signif - 1) or a == 0:
        return f"{v:,.0f}"
    digits = signif - 1 - math.floor(math.log10(a))
    if abs(round(v, digits)) >= 10 ** (signif - digits):  # 9.996 rounds up to 10.0, not 10.00
        digits -= 1
    return f"{v:,.{max(digits, 0)}f}"
