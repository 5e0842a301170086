"""`compare_methods`: render one scene with several span methods and measure each against a reference."""
from __future__ import annotations

from typing import Any, Iterable

from ..errors import ShadelabError
from ..frame import Frame
from ..progress import Progress
from .model import Comparison


def compare_methods(scene=None, methods: Iterable[str] | str | None = None, reference: str = "phong",
                    threads: int | None = None, *, mesh=None, ops: bool = True,
                    progress: bool | None = None) -> Comparison:
    """Render `scene` with every method in `methods` (spec strings, or one method-list string; None:
    `spans.registry.DEFAULT_METHODS`) and measure each against `reference` (rendered too when not listed).

    The mesh is loaded once (one Renderer); a warm-up frame keeps the kernels' compilation or cache
    loading out of the first method's time. `ops` adds operation counts per pixel. `progress`: a bar on
    stderr (None: only when stderr is a terminal).
    """
    from ..renderer import Renderer, as_scene
    from ..spans.registry import parse_method

    order, ref_key, notes = distinct_methods(methods, reference, "compare")
    if not any(k == ref_key for k, _ in order):
        order.insert(0, (ref_key, parse_method(reference)))
    sc = as_scene(scene)
    for _, p in order:  # SceneError before anything renders where a method cannot draw the scene (truth)
        p.params_for(sc)

    frames: dict[str, Frame] = {}
    with Renderer(sc, mesh=mesh, threads=threads) as r, Progress(len(order) + 1, "rendering", progress) as bar:
        for text, p in order:  # warm-up: every method's kernels compiled or loaded, not timed
            bar.step(f"{text} (warm-up)")
            r.render(p)
        bar.advance()
        for text, p in order:
            bar.step(text)
            frames[text] = r.render(p)
            bar.advance()
    cmp = Comparison.from_frames(frames, ref_key, scene=sc, notes=notes)
    if ops:
        cmp.add_ops()
    else:
        cmp.ops_note = "operation counts not requested"
    return cmp


def distinct_methods(methods: Iterable[str] | str | None, reference: str,
                     what: str) -> tuple[list, str, list[str]]:
    """([(spec as written, MethodSpec)] with each distinct method once, the key the reference goes by,
    notes on what was merged) for a method list (None: `DEFAULT_METHODS`). The reference's key is its
    spec as written in the list when the list has it, else `reference` itself (the caller renders it).
    `what` names the caller in the error for an empty list."""
    from ..spans.registry import DEFAULT_METHODS, parse_method, split_methods

    specs = list(DEFAULT_METHODS) if methods is None else split_methods(methods)
    if not specs:
        raise ShadelabError(f"{what}: no methods to {what}")
    parsed = [parse_method(s) for s in specs]
    ref_spec = parse_method(reference)
    notes: list[str] = []
    order: list[tuple[str, Any]] = []
    seen: dict[str, str] = {}
    for text, p in zip(specs, parsed):
        canon = str(p)
        if canon in seen:
            notes.append(f"{text!s} is the same method as {seen[canon]!s}: rendered once")
            continue
        seen[canon] = text.strip()
        order.append((text.strip(), p))
    return order, seen.get(str(ref_spec), reference.strip()), notes
