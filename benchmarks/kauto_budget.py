"""How binary:k=auto's default budget was chosen: the largest budget at which the 8-bit colour error against
phong stays <= 1 level on every shared mesh, at every size and with both tail rules.

Every mesh file under the shared meshes, framed by `shadelab.scene.framing` (a point light and a local
viewer: N, L and V interpolated), rendered with phong and with binary:k=auto at each budget; the largest
|difference| of the 8-bit images (`shadelab.compare`'s level_max) and the largest normal angle error.

    python benchmarks/kauto_budget.py [--sizes 256,512,1024,2048] [--budgets 0.05,0.1,0.2,0.5,1]
                                      [-o benchmarks/results/kauto_budget]

Writes OUT.json (every figure) and OUT.txt (the table and the choice). The images do not depend on the
machine, so neither does the choice.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import shadelab
from shadelab.mesh import load_mesh_file
from shadelab.paths import meshes_dir
from shadelab.renderer import Renderer
from shadelab.scene import Scene
from shadelab.scene.framing import framed_scene_dict
from shadelab.sweep.plan import find_meshes


def shared_scenes(size: int):
    """(name, mesh, scene) for every mesh file of the shared meshes, framed at size x size."""
    for path in find_meshes([str(meshes_dir())]):
        mesh = load_mesh_file(path, "auto")
        yield path.parent.name, mesh, Scene.from_dict(framed_scene_dict(path, size, size, mesh.bounds()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="256,512,1024,2048")
    ap.add_argument("--budgets", default="0.05,0.1,0.2,0.5,1")
    ap.add_argument("-o", "--out", default=str(Path(__file__).parent / "results" / "kauto_budget"))
    a = ap.parse_args()
    sizes = [int(s) for s in a.sizes.split(",")]
    budgets = [float(b) for b in a.budgets.split(",")]
    rows, fixed = [], []
    t0 = time.time()
    for size in sizes:
        for name, mesh, sc in shared_scenes(size):
            with Renderer(sc, mesh=mesh) as r:
                ref = r.render("phong")
                for spec in ["binary:k=2"] + [f"binary:k={k},tail=exact" for k in range(1, 7)]:
                    c = shadelab.compare(r.render(spec), ref)
                    fixed.append({"mesh": name, "size": size, "spec": spec, "level_max": c["level_max"],
                                  "angle_max_deg": c["angle_max_deg"]})
                for tail in ("extend", "exact"):
                    for b in budgets:
                        spec = f"binary:k=auto,budget={b},tail={tail}"
                        c = shadelab.compare(r.render(spec), ref)
                        rows.append({"mesh": name, "size": size, "tail": tail, "budget": b,
                                     "level_max": c["level_max"], "angle_max_deg": c["angle_max_deg"],
                                     "frac_over_1": c["frac_over_1"], "pixels": c["pixels"]})
                        print(f"{name:12s} {size:5d} {tail:6s} B={b:<5g} level_max {c['level_max']:3d} "
                              f"angle_max {c['angle_max_deg']:.4f}", flush=True)
    ok = [b for b in budgets if all(r["level_max"] <= 1 for r in rows if r["budget"] == b)]
    choice = max(ok) if ok else None
    lines = ["binary:k=auto: largest 8-bit error against phong (levels) and largest normal angle error (deg)",
             f"sizes {sizes}, every shared mesh framed by shadelab.scene.framing, both tails; "
             f"{time.time() - t0:.0f} s", "",
             "| mesh | size | tail | " + " | ".join(f"B={b:g}" for b in budgets) + " |",
             "|---|---|---|" + "---|" * len(budgets)]
    for size in sizes:
        for name in dict.fromkeys(r["mesh"] for r in rows):
            for tail in ("extend", "exact"):
                cells = [next((f"{r['level_max']} / {r['angle_max_deg']:.3f}°" for r in rows
                               if (r["mesh"], r["size"], r["tail"], r["budget"]) == (name, size, tail, b)), "")
                         for b in budgets]
                if any(cells):
                    lines.append(f"| {name} | {size} | {tail} | " + " | ".join(cells) + " |")
    lines += ["", f"budgets with level_max <= 1 everywhere: {ok}", f"chosen default budget: {choice}", "",
              f"beside them (levels / deg): binary:k=2 (the paper's tail) and the best fixed k (tail=exact: the "
              f"largest k whose angle error is <= k=auto's at the chosen budget, tail=exact)", "",
              "| mesh | size | k=auto (exact), chosen B | binary:k=2 | best fixed k |", "|---|---|---|---|---|"]
    for size in sizes:
        for name in dict.fromkeys(r["mesh"] for r in rows):
            au = next((r for r in rows if (r["mesh"], r["size"], r["tail"], r["budget"]) ==
                       (name, size, "exact", choice)), None)
            if au is None:
                continue
            k2 = next(r for r in fixed if (r["mesh"], r["size"], r["spec"]) == (name, size, "binary:k=2"))
            ok_k = [r for r in fixed if (r["mesh"], r["size"]) == (name, size) and r["spec"] != "binary:k=2"
                    and r["angle_max_deg"] <= au["angle_max_deg"]]
            best = ok_k[-1] if ok_k else None
            lines.append(f"| {name} | {size} | {au['level_max']} / {au['angle_max_deg']:.3f} | "
                         f"{k2['level_max']} / {k2['angle_max_deg']:.3f} | "
                         + (f"{best['spec']}: {best['level_max']} / {best['angle_max_deg']:.3f} |" if best else
                            "none |"))
    Path(a.out + ".txt").write_text("\n".join(lines) + "\n")
    Path(a.out + ".json").write_text(json.dumps({"sizes": sizes, "budgets": budgets, "rows": rows,
                                                 "within_1_level": ok, "choice": choice, "fixed": fixed},
                                                indent=1))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
