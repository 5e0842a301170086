"""`shadelab ops`: exact operation counts per span method (from the renderer's own source), and `--paper`:
the paper's claims checked against those counts and against time measured on this machine."""
from __future__ import annotations

import json
from typing import List, Optional

import typer

from .app import command, fail


#: Span pixels (summed over the methods) above which the methods are counted one by one, so the progress
#: bar can say which one runs: counting runs the kernels uncompiled, ~50 s for the default methods at the
#: largest span, while each extra counting process costs ~0.5 s.
STEP_PIXELS = 20_000


def _table_rows(methods, span, triangle_pixels, vectors):
    from ..errors import ShadelabError
    from ..ops import OPS, STAGES, count_many
    from ..ops.claims import k_histogram
    from ..progress import Progress

    rows = []
    try:
        with Progress(len(methods), "counting operations") as bar:
            if triangle_pixels is None:
                if span * len(methods) >= STEP_PIXELS:
                    res = []
                    for m in methods:
                        bar.step(m)
                        res += count_many([(m, span, vectors)])
                        bar.advance()
                else:
                    bar.step(", ".join(methods))
                    res = count_many([(m, span, vectors) for m in methods])
                for m, r in zip(methods, res):
                    hist = k_histogram(m, vectors, span=span)
                    for st in STAGES + ("total",):
                        row = {"method": m, "vectors": vectors, "span_pixels": span, "stage": st,
                               **({"k_histogram": hist} if hist else {})}
                        row.update({op: r[st].get(op, 0) for op in OPS})
                        row.update({f"{op}_per_px": r[st].get(op, 0) / span for op in OPS})
                        rows.append(row)
            else:
                from ..ops.claims import workload_counts

                for m in methods:
                    bar.step(m)
                    w = workload_counts(m, vectors, pixels=triangle_pixels)
                    hist = k_histogram(m, vectors, pixels=triangle_pixels)
                    bar.advance()
                    for st in STAGES + ("total",):
                        row = {"method": m, "vectors": vectors, "span_pixels": w["mean_span"], "stage": st,
                               **({"k_histogram": hist} if hist else {}),
                               "triangle_pixels": triangle_pixels, "pixels_per_triangle": w["pixels_per_triangle"]}
                        row.update({op: w["per_triangle"][st].get(op, 0) for op in OPS})
                        row.update({f"{op}_per_px": w["per_px"][st].get(op, 0) for op in OPS})
                        rows.append(row)
    except (ShadelabError, RuntimeError) as exc:
        fail(str(exc).splitlines()[0])
    return rows


@command()
def ops(
    method: Optional[List[str]] = typer.Option(None, "--method", "-m",
                                               help="Span method spec (repeatable). Default: the paper's set."),
    span: Optional[int] = typer.Option(None, "--span", help="Span length X in pixels (default 100)."),
    triangle_pixels: Optional[float] = typer.Option(
        None, "--triangle-pixels", help="Count over the seeded workload of random triangles of P pixels "
                                        "(per triangle); instead of --span."),
    vectors: str = typer.Option("N", "--vectors", help="N (normal only) or NLV (normal, point light, local "
                                                       "viewer)."),
    paper: bool = typer.Option(False, "--paper", help="Check every claim of the paper."),
    no_measure: bool = typer.Option(False, "--no-measure", help="With --paper: skip timing (counts only)."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of a table."),
):
    """Exact operation counts (add, mul, div, sqrt, trig, pow, cmp) per stage, per span and per pixel."""
    from ..errors import ShadelabError
    from ..ops import MAX_SPAN
    from ..spans.registry import DEFAULT_METHODS, parse_method

    if paper:
        from ..ops.claims import paper_claims

        try:
            claims = paper_claims(measure=not no_measure)
        except (ShadelabError, RuntimeError) as exc:
            fail(str(exc).splitlines()[0])
        if as_json:
            typer.echo(json.dumps(claims, indent=1))
        else:
            _print_claims(claims)
        return
    if vectors not in ("N", "NLV"):
        fail(f"--vectors: must be N or NLV, got {vectors!r}")
    if span is not None and triangle_pixels is not None:
        fail("--span and --triangle-pixels exclude each other")
    if triangle_pixels is not None and not (1.0 <= triangle_pixels <= 1e5):
        fail(f"--triangle-pixels: must be in 1..100000, got {triangle_pixels}")
    if span is None and triangle_pixels is None:
        span = 100
    if span is not None and not (1 <= span <= MAX_SPAN):
        fail(f"--span: must be in 1..{MAX_SPAN}, got {span}")
    methods = list(method) if method else list(DEFAULT_METHODS)
    for m in methods:
        try:
            parse_method(m)
        except ShadelabError as exc:
            fail(str(exc).splitlines()[0])
    rows = _table_rows(methods, span, triangle_pixels, vectors)
    if as_json:
        typer.echo(json.dumps(rows, indent=1))
        return
    _print_table(rows, span, triangle_pixels, vectors)


def _print_table(rows, span, triangle_pixels, vectors):
    from ..ops import OPS
    from ..tables import console, method_label, num, table

    what = f"span of {span} px" if triangle_pixels is None else \
        f"seeded triangle of ~{triangle_pixels:g} px"
    cols = [op for op in OPS if any(r[op] for r in rows)]  # an operation no method executes: no column
    left_out = [op for op in OPS if op not in cols]
    t = table(f"operations per {what}, vectors {vectors}; under each count, per pixel in parentheses"
              + (f"; none of {', '.join(left_out)}" if left_out else ""))
    t.add_column("method, stage")
    for c in cols:
        t.add_column(c, justify="right")
    last = None
    for r in rows:
        if r["method"] != last:  # the method on a row of its own: the table keeps to 80 columns
            t.add_section()
            t.add_row(method_label(r["method"]))
            last = r["method"]
        t.add_row("  " + r["stage"], *(
            (str(int(r[op])) if float(r[op]).is_integer() else num(r[op], 4)) + f"\n({r[op + '_per_px']:.2f})"
            if r[op] else "0" for op in cols))
    console().print(t)
    seen = set()
    for r in rows:  # k=auto: the k chosen per span, on the spans counted above
        if "k_histogram" in r and r["method"] not in seen:
            seen.add(r["method"])
            h = r["k_histogram"]
            total = sum(h.values())
            what = "per span and vector (span vectors)" if r["method"].startswith("equal-angle") else "per span (spans)"
            console().print(f"{method_label(r['method'])}: k chosen {what}: "
                            + ", ".join(f"k={k} {v} ({100 * v / total:.0f} %)" for k, v in h.items()))


def _print_claims(claims):
    """Each claim as a block of labelled lines: a five-column table of sentences broke words at 80 columns."""
    from ..tables import console, table

    t = table("the paper's claims against exact counts and this machine", show_header=False)
    t.add_column("")
    t.add_column("")
    for i, c in enumerate(claims, 1):
        t.add_section()
        for label, text in ((f"{i}. claim", c["claim"]), ("paper", c["paper"]), ("ours", c["measured"]),
                            ("verdict", c["verdict"]), ("why", c["note"])):
            t.add_row(label, str(text))
    console().print(t)
