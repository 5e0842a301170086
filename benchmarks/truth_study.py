"""Accuracy against the true surface (issue 24): `python benchmarks/truth_study.py`.

On the built-in sphere (subdivisions 2, 3, 4) and torus (24, 48, 96 segments around, half as many around
the tube), each at 256x256 and 512x512 (the scenes of examples/sphere.json and examples/torus.json):

- still frames: every method's normal-angle error against `truth` (the analytic surface's normal at each
  pixel's interpolated surface point, lit the same way) - mean, p99, max - and its colour error in 8-bit
  levels (flat and gouraud carry no normals: colour only); phong against truth is the tessellation's own
  error, the floor of every method that interpolates the vertex normals;
- object motion (the mesh turning about its axis, camera and light still: Kuijk & Blake's moving object):
  OBJECT_FRAMES frames over OBJECT_DEGREES; the surface turns into itself, so truth's image stands still
  and a method's temporal error against truth is how much its image crawls as the mesh moves under it;
- light motion (the light circling the line of sight): LIGHT_FRAMES frames over LIGHT_DEGREES, the
  temporal error against truth.

The temporal error is `shadelab.animation.temporal`'s (|change of the method - change of the reference|,
largest channel, levels; pops: pixel-frames over 8 levels), with truth as the reference, through
`shadelab.animate(..., reference="truth")`. Every figure is deterministic (the images do not depend on
the machine or the thread count); the run's time is what the machine gave.

Writes benchmarks/results/truth_study.json (every figure), benchmarks/results/truth_study.md (the tables)
and src/shadelab/data/truth_study.json (the figures `shadelab ops --paper` reads for Kuijk & Blake's
claim). `--quick`: one small case of each primitive, to try the script (writes nothing unless -o says).
"""
from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MESHES = [("sphere", {"subdivisions": s}) for s in (2, 3, 4)] + \
         [("torus", {"segments": n, "minor_segments": n // 2}) for n in (24, 48, 96)]
SIZES = (256, 512)
BINARY = [f"binary:k={k}" + t for k in range(1, 6) for t in ("", ",tail=exact")]
METHODS = ["flat", "gouraud", "phong", "phong-scalar", "slerp", *BINARY, "equal-angle"]
#: the methods Kuijk & Blake's claim compares: angular interpolation against linear (Phong's)
ANGULAR, LINEAR = ("slerp", "equal-angle"), "phong"
OBJECT_FRAMES, OBJECT_DEGREES = 12, 7.5    # 0.625 degrees a frame: half a period of the 24-segment torus
LIGHT_FRAMES, LIGHT_DEGREES = 12, 60.0     # 5 degrees a frame, as `shadelab animate`'s default step
STILL_KEYS = ("angle_mean_deg", "angle_p99_deg", "angle_max_deg", "level_mean", "level_p99", "level_max", "pixels")
MOTION_KEYS = ("temporal_mean", "temporal_p99", "temporal_max", "pops", "temporal_pixels")


def methods_available() -> tuple[list[str], list[str]]:
    """The study's methods, with `binary:k=auto` where the registry has it (issue 22); notes."""
    from shadelab.errors import MethodSpecError
    from shadelab.spans.registry import parse_method

    methods, notes = list(METHODS), []
    try:
        methods.insert(methods.index("equal-angle"), str(parse_method("binary:k=auto")))
    except MethodSpecError as exc:
        notes.append(f"binary:k=auto not measured: {exc}")
    return methods, notes


def scene_for(prim: str, params: dict, size: int):
    from shadelab.scene import load_scene

    sc = load_scene(ROOT / "examples" / f"{prim}.json")
    return sc.with_changes(mesh={"primitive": prim, **params}).with_image_size(size, size)


def case_name(prim: str, params: dict) -> str:
    return f"sphere s={params['subdivisions']}" if prim == "sphere" else \
        f"torus {params['segments']}x{params['minor_segments']}"


def vertex_normal_error(prim: str, params: dict, mesh) -> dict:
    """Angle (degrees) between the mesh's smooth vertex normals and the analytic ones at the vertices:
    phong's error against truth at the vertices, the part of it that interpolation does not add."""
    import numpy as np

    from shadelab.analytic import true_normals

    R = float(params.get("major_radius", 1.0)) if prim == "torus" else 0.0
    n = true_normals(prim, R, mesh.positions)
    ang = np.degrees(np.arctan2(np.linalg.norm(np.cross(n, mesh.normals), axis=1), (n * mesh.normals).sum(1)))
    return {"max_deg": float(ang.max()), "mean_deg": float(ang.mean())}


def run_case(prim: str, params: dict, size: int, methods: list[str]) -> dict:
    import shadelab
    from shadelab.metrics import compare

    sc = scene_for(prim, params, size)
    out = {"mesh": case_name(prim, params), "primitive": prim, "params": params, "size": size, "still": {},
           "object": {}, "light": {}}
    with shadelab.Renderer(sc) as r:
        out["triangles"] = int(r.mesh.faces.shape[0])
        out["vertex_normals"] = vertex_normal_error(prim, params, r.mesh)
        truth = r.render("truth")
        for m in methods:
            acc = compare(r.render(m), truth)
            out["still"][m] = {k: acc[k] for k in STILL_KEYS}
        mesh = r.mesh
    for motion, frames, degrees in (("object", OBJECT_FRAMES, OBJECT_DEGREES), ("light", LIGHT_FRAMES, LIGHT_DEGREES)):
        a = shadelab.animate(sc, methods, frames=frames, motion=motion, degrees=degrees, reference="truth",
                             mesh=mesh, keep_frames=False, progress=False)
        for m in methods:
            out[motion][m] = {k: a.metrics[m][k] for k in MOTION_KEYS}
    return out


def claim_figures(cases: list[dict]) -> list[dict]:
    """Per case, the object-motion temporal error of the angular methods and of Phong (what ops --paper reads)."""
    rows = []
    for c in cases:
        lin = c["object"][LINEAR]
        rows.append({"mesh": c["mesh"], "size": c["size"], "linear": LINEAR,
                     "linear_temporal_mean": lin["temporal_mean"], "linear_pops": lin["pops"],
                     "angular": {m: {"temporal_mean": c["object"][m]["temporal_mean"], "pops": c["object"][m]["pops"]}
                                 for m in ANGULAR},
                     "gouraud_temporal_mean": c["object"]["gouraud"]["temporal_mean"],
                     "light_gouraud_temporal_mean": c["light"]["gouraud"]["temporal_mean"],
                     "light_linear_temporal_mean": c["light"][LINEAR]["temporal_mean"],
                     "light_angular": {m: c["light"][m]["temporal_mean"] for m in ANGULAR}})
    return rows


def _f(v, nd=3):
    return "–" if v is None else (f"{v:.{nd}f}" if isinstance(v, float) else str(v))


def markdown(res: dict) -> str:
    lines = ["# Accuracy against the true surface (issue 24)", "",
             f"`python benchmarks/truth_study.py` — {res['machine']}; {res['seconds']:.0f} s. "
             "Every figure is deterministic (images do not depend on the machine or thread count).", "",
             f"Object motion: {OBJECT_FRAMES} frames over {OBJECT_DEGREES:g}° (the mesh turning about its axis; "
             f"camera and light still). Light motion: {LIGHT_FRAMES} frames over {LIGHT_DEGREES:g}°. "
             "Temporal error: levels (largest channel) of |change of the method − change of truth|; pops: "
             "pixel-frames over 8 levels.", ""]
    lines += [f"- {n}" for n in res["notes"]]
    for c in res["cases"]:
        vn = c["vertex_normals"]
        lines += ["", f"## {c['mesh']}, {c['size']}×{c['size']} ({c['triangles']} triangles)", "",
                  f"Smooth vertex normals against the analytic ones: mean {vn['mean_deg']:.4f}°, max "
                  f"{vn['max_deg']:.4f}°.", "",
                  "| method | angle mean ° | p99 ° | max ° | colour mean | p99 | max | object: temporal mean | "
                  "p99 | pops | light: temporal mean | p99 | pops |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for m, s in c["still"].items():
            o, li = c["object"][m], c["light"][m]
            lines.append(f"| {m} | {_f(s['angle_mean_deg'], 4)} | {_f(s['angle_p99_deg'], 4)} | "
                         f"{_f(s['angle_max_deg'], 4)} | {_f(s['level_mean'])} | {_f(s['level_p99'], 1)} | "
                         f"{s['level_max']} | {_f(o['temporal_mean'], 4)} | {_f(o['temporal_p99'], 1)} | {o['pops']} | "
                         f"{_f(li['temporal_mean'], 4)} | {_f(li['temporal_p99'], 1)} | {li['pops']} |")
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one small case per primitive, nothing written "
                                                         "unless --json/--md say where")
    ap.add_argument("--json", type=Path, default=None, help="default: benchmarks/results/truth_study.json")
    ap.add_argument("--md", type=Path, default=None, help="default: benchmarks/results/truth_study.md")
    ap.add_argument("--claim-json", type=Path, default=None,
                    help="default: src/shadelab/data/truth_study.json (what ops --paper reads)")
    ap.add_argument("--from", dest="source", type=Path, default=None,
                    help="rebuild the tables and the claim file from this run's JSON (nothing rendered)")
    args = ap.parse_args()
    if args.source is not None:
        res = json.loads(args.source.read_text())
        return write(args, res, quick=False)
    from shadelab.bench.machine import machine_info

    methods, notes = methods_available()
    meshes, sizes = (MESHES[:1] + MESHES[3:4], (128,)) if args.quick else (MESHES, SIZES)
    load = os.getloadavg()
    t0 = time.perf_counter()
    cases = []
    for prim, params in meshes:
        for size in sizes:
            c = run_case(prim, params, size, methods)
            cases.append(c)
            ph = c["still"]["phong"]
            print(f"{c['mesh']} {size}: phong vs truth mean {ph['angle_mean_deg']:.4f}°, max "
                  f"{ph['angle_max_deg']:.4f}°; object motion temporal mean phong "
                  f"{c['object']['phong']['temporal_mean']:.4f}, slerp {c['object']['slerp']['temporal_mean']:.4f}",
                  flush=True)
    info = machine_info()
    res = {"machine": f"{info.get('cpu_model') or '?'}, load average {load[0]:.1f} at the start",
           "machine_info": info, "seconds": time.perf_counter() - t0, "methods": methods, "notes": notes,
           "object_motion": {"frames": OBJECT_FRAMES, "degrees": OBJECT_DEGREES},
           "light_motion": {"frames": LIGHT_FRAMES, "degrees": LIGHT_DEGREES}, "cases": cases}
    return write(args, res, quick=args.quick)


def write(args, res: dict, quick: bool) -> int:
    """The JSON, the tables and the claim file of run `res` (to the defaults unless quick or told)."""
    cases = res["cases"]
    claim = {"source": "benchmarks/truth_study.py (committed run: benchmarks/results/truth_study.json)",
             "machine": res["machine"], "object_motion": res["object_motion"], "light_motion": res["light_motion"],
             "angular": list(ANGULAR), "linear": LINEAR, "cases": claim_figures(cases)}
    outs = [(args.json, json.dumps(res, indent=1) + "\n"), (args.md, markdown(res)),
            (args.claim_json, json.dumps(claim, indent=1) + "\n")]
    defaults = [ROOT / "benchmarks/results/truth_study.json", ROOT / "benchmarks/results/truth_study.md",
                ROOT / "src/shadelab/data/truth_study.json"]
    for (path, text), default in zip(outs, defaults):
        if path is None and not quick:
            path = default
        if path is not None:
            path.write_text(text)
            print(f"-> {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
