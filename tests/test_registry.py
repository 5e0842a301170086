"""The method registry is the one list: every registered method is routed, counted and within the kernels'
scratch, and a new method plugs in through the same public path (`spans.registry.register`)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import shadelab
from shadelab._jit import kernel
from shadelab.errors import MethodSpecError
from shadelab.spans.counts import ops, zero
from shadelab.spans.registry import METHODS, Inputs, Kind, Method, methods_table, parse_method, register, unregister


def _specs_at_limits(m):
    """Every method's spec at each parameter's bounds (ints: lo, hi and their words; choices: each;
    floats: hi and a thousandth of it), a parameter declared only with another's value only with it."""
    specs = [{}]
    for p in m.params:
        vals = ((p.lo, p.hi) + tuple(w for w, _ in p.words) if p.kind == "int" else
                (p.hi, p.hi / 1000) if p.kind == "float" else p.choices)
        specs = [{**s, p.name: v} for s in specs for v in vals] + (
            [s for s in specs if s.get(p.only_with[0]) != p.only_with[1]] if p.only_with else [])
        if p.only_with:
            specs = [s for s in specs if p.name not in s or s.get(p.only_with[0]) == p.only_with[1]]
    return [m.name + (":" + ",".join(f"{k}={v}" for k, v in s.items()) if s else "") for s in specs]


@pytest.mark.parametrize("name", list(METHODS))
def test_every_method_is_routed(name):
    sc = shadelab.default_scene().with_image_size(40, 32)
    if METHODS[name].scene_params is not None:  # truth: an analytic primitive
        sc = sc.with_changes(mesh={"primitive": "torus"}, camera={"eye": [0, 1.5, 2.5], "target": [0, 0, 0]})
    f = shadelab.render(sc, name)
    assert f.method == str(parse_method(name)) and f.mask.sum() > 150
    assert (f.color[f.mask] != np.asarray(sc.image.background, np.float32)).any(axis=-1).mean() > 0.9
    if METHODS[name].inputs in (Inputs.VECTORS, Inputs.POSITION):
        assert np.abs(np.linalg.norm(f.normal[f.mask], axis=-1) - 1).max() < 1e-3


def test_every_method_has_counts_kind_and_summary():
    for m in METHODS.values():
        assert callable(m.counts) and m.summary and isinstance(m.kind, Kind) and isinstance(m.inputs, Inputs)
        assert sum(x is not None for x in (m.span, m.batch, m.variants)) == 1
        assert (m.variants is None) == (m.variant is None)
        assert m.id >= 0 and METHODS[m.name] is m
    assert [r["name"] for r in methods_table()] == list(METHODS)


_BOUNDS = textwrap.dedent("""
    import json, sys
    import numpy as np
    from shadelab.shading.stage import OVERSHOOT
    from shadelab.spans.batch import Scratch, SpanBatch
    from shadelab.spans.dispatch import fill_spans
    from shadelab.spans.registry import METHODS, parse_method
    pad = max(m.scratch for m in METHODS.values())
    bad = []
    for spec in json.load(sys.stdin):
        ms = parse_method(spec)
        for n in (1, 2, 3, 5, 17, 40):
            C = 9
            one = np.ones(1, np.int64)
            # 9 vector components, then truth's position x q and q (Inputs.POSITION: 3 * nvec + 4)
            A0 = np.full((1, 13), 0.5, np.float32); DA = np.full((1, 13), 0.01, np.float32)
            A0[0, 3] = 1.0  # gouraud's q
            out = np.zeros((C, 1, n + OVERSHOOT), np.float32)   # exactly what the band kernel gives
            tmp = np.zeros((C, 1, n + pad + 2), np.float32)
            try:
                fill_spans(ms, ms.iparams, SpanBatch(1, one * n, one * 0, one * 0, A0, DA), 3,
                           out, Scratch(tmp, np.zeros(13, np.float32), np.zeros(13, np.float32)))
            except IndexError as e:
                bad.append(f"{spec} n={n}: {e}")
    json.dump(bad, sys.stdout)
""")


def test_every_method_stays_within_the_scratch_the_kernels_give_it():
    """Uncompiled (numpy checks every index), each method at its parameters' limits on short spans: it
    writes nothing past OVERSHOOT in the G-buffer and nothing past its declared `scratch` in tmp."""
    specs = [s for m in METHODS.values() for s in _specs_at_limits(m)]
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    r = subprocess.run([sys.executable, "-c", _BOUNDS], input=json.dumps(specs), capture_output=True, text=True,
                       env=env, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads(r.stdout) == []
    assert len(specs) >= 12


# --------------------------------------------------------------------------- a toy method, plugged in


@kernel(stage="normalize", inline="always")
def fill_toward(n, a0, da, c, out, row, x0, tmp, params):
    """Every pixel's vector is a fixed unit vector chosen by the parameter: +x, +y or +z."""
    axis = params[0]
    for i in range(n):
        for k in range(3):
            out[c + k, row, x0 + i] = np.float32(1.0) if k == axis else np.float32(0.0)


def _toward_counts(X, p):
    return zero(), ops()


def test_a_new_method_plugs_in_through_the_registry():
    from shadelab.spans.registry import Param

    m = register(Method("toy-toward", Kind.UNIT, Inputs.VECTORS, "test method: a constant unit vector",
                        params=(Param("axis", 2, "int", "0, 1, 2: x, y, z", lo=0, hi=2),),
                        span=fill_toward, counts=_toward_counts))
    try:
        assert m.id >= 1000  # registered from outside the package: an id of its own source
        with pytest.raises(MethodSpecError, match="already registered"):
            register(m)
        sc = shadelab.default_scene().with_image_size(48, 40)
        for axis in (1, 2):
            f = shadelab.render(sc, f"toy-toward:axis={axis}")
            want = np.zeros(3, np.float32)
            want[axis] = 1.0
            assert f.mask.sum() > 200 and (f.normal[f.mask] == want).all()
        with pytest.raises(MethodSpecError, match="axis must be in 0..2"):
            parse_method("toy-toward:axis=3")
        assert "toy-toward" in [r["name"] for r in methods_table()]
    finally:
        unregister("toy-toward")
    assert "toy-toward" not in METHODS


# --------------------------------------------------------------------------- the documented example


def _doc_example() -> str:
    """The worked example of docs/span-interface.md, as a module of its own (absolute imports)."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "span-interface.md").read_text(encoding="utf-8")
    block = text.split("# src/shadelab/spans/midpoint.py\n", 1)[1].split("```", 1)[0]
    return block.replace("from .._jit", "from shadelab._jit").replace("from .", "from shadelab.spans.")


_DOC_CHILD = textwrap.dedent("""
    import json, sys
    from shadelab import _jit
    from shadelab.ops import counting
    from shadelab.ops.forms import closed_form
    import importlib.util
    spec = importlib.util.spec_from_file_location("midpoint_doc", sys.argv[1])
    spec.loader.exec_module(importlib.util.module_from_spec(spec))
    counting._STACK = _jit.STAGE_STACK
    counting.install_counting_numpy()
    bad = []
    for X in (1, 2, 3, 8, 31):
        got = counting.count_job({"spec": "midpoint", "span": X})
        want = closed_form("midpoint", X)
        for stage in ("interpolate", "normalize"):
            g = {k: v for k, v in got[stage].items() if v}
            w = {k: v for k, v in want[stage].items() if v}
            if g != w:
                bad.append([X, stage, g, w])
    json.dump(bad, sys.stdout)
""")


def test_the_documented_example_method_renders_and_counts_as_its_form_says(tmp_path):
    """docs/span-interface.md's `midpoint` method, run as written: it renders (one unit normal per span:
    along a row inside one triangle the normal does not change) and its closed form equals its counts."""
    import importlib.util

    path = tmp_path / "midpoint_doc.py"
    path.write_text(_doc_example(), encoding="utf-8")
    spec = importlib.util.spec_from_file_location("midpoint_doc", path)
    spec.loader.exec_module(importlib.util.module_from_spec(spec))
    try:
        sc = shadelab.default_scene().with_image_size(160, 120)
        share = {}
        for name in ("midpoint", "phong"):
            f = shadelab.render(sc, name)
            n = f.normal[f.mask]
            assert f.mask.sum() > 2000 and np.abs(np.linalg.norm(n, axis=-1) - 1).max() < 1e-5
            both = f.mask[:, 1:] & f.mask[:, :-1]
            share[name] = ((f.normal[:, 1:] == f.normal[:, :-1]).all(-1) & both).sum() / both.sum()
        # pixels next to each other in one span share a normal (measured 0.31 of the pairs on the dense
        # default teapot, whose spans are short), phong's never do (0.0)
        assert share["midpoint"] > 0.25 and share["phong"] < 0.01, share
    finally:
        unregister("midpoint")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", SHADELAB_COUNTING="1")
    r = subprocess.run([sys.executable, "-c", _DOC_CHILD, str(path)], capture_output=True, text=True, env=env,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads(r.stdout) == []
