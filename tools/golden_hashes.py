"""Golden hashes of every image the image tests pin: the 8-bit colour, the depth and the coverage of each
scene x method pair of tests/test_pinned_images.py, rendered at 1, 2 and 3 threads, under two compile
histories.

    python tools/golden_hashes.py            # write tests/data/golden_hashes.json (this CPU's entry)
    python tools/golden_hashes.py --check    # compare with it: every hash must be equal (exit 1 if not)

Why: the kernel reshape (visibility compiled once, each method a small kernel) must not change one pixel.
The file holds one set per CPU (numba compiles for the host: vector widths and FMA differ) and history,
each made from the code before the reshape; `--check` also says whether the three thread counts agree.

Histories: numba's machine code for the same source differs at the ulp level with the compile history
(docs/design.md), and at a rounding boundary that moves an 8-bit value. Measured on the code before the
reshape (209cc81): its images compiled in the process that draws them and its images loaded from its
cache differ in 8-bit colour in 9 of the 96 (binary, equal-angle, phong-scalar on the teapot scenes).
So each history is compared with its own: "compiled" (a fresh cache folder, everything compiled in the
drawing process: the first frame's second compile process is switched off, SHADELAB_WARM_CHILD=1) and
"cached" (the same folder again: everything loaded).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "3")  # three threads on any machine (numba's limit is its pool)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

DATA = ROOT / "tests" / "data" / "golden_hashes.json"
THREADS = (1, 2, 3)


def _sha(a) -> str:
    import numpy as np

    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()[:16]


def current(threads=THREADS) -> dict:
    """{"scene/method": {"rgb8", "depth", "mask"} hashes}, and whether every thread count agreed."""
    import shadelab
    import test_pinned_images as pins
    from shadelab.mesh import load_mesh
    from shadelab.paths import meshes_dir
    from shadelab.scene import Scene

    out, disagree = {}, []
    for name, d in pins._scenes(meshes_dir()).items():
        sc = Scene.from_dict(d)
        mesh = load_mesh(sc.mesh, sc.normals)
        for m in pins.METHODS:
            seen = []
            for t in threads:
                f = shadelab.render(sc, m, mesh=mesh, threads=t)
                seen.append({"rgb8": _sha(f.rgb8()), "depth": _sha(f.depth), "mask": _sha(f.mask)})
            if any(s != seen[0] for s in seen):
                disagree.append(f"{name}/{m}")
            out[f"{name}/{m}"] = seen[0]
    return out, disagree


HISTORIES = ("compiled", "cached")


def _child(path: str) -> int:
    now, disagree = current()
    Path(path).write_text(json.dumps({"images": now, "disagree": disagree}))
    return 0


def histories() -> tuple[dict, list]:
    """{history: images} and the cases whose thread counts disagreed, each history in a process of its own."""
    import subprocess
    import tempfile

    out, disagree = {}, []
    with tempfile.TemporaryDirectory(prefix="golden-") as tmp:
        env = dict(os.environ, SHADELAB_CACHE_DIR=str(Path(tmp) / "cache"), SHADELAB_WARM_CHILD="1")
        for h in HISTORIES:
            res = Path(tmp) / f"{h}.json"
            subprocess.run([sys.executable, __file__, "--child", str(res)], env=env, check=True)
            got = json.loads(res.read_text())
            out[h] = got["images"]
            disagree += [f"{h}: {c}" for c in got["disagree"]]
    return out, disagree


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the file instead of writing it")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        return _child(a.child)
    import test_pinned_images as pins

    cpu = pins._cpu()
    now, disagree = histories()
    for case in disagree:
        print(f"threads disagree: {case}")
    saved = json.loads(DATA.read_text()) if DATA.is_file() else {}
    if a.check:
        if cpu not in saved or set(saved[cpu]) != set(HISTORIES):
            print(f"golden_hashes: no set for {cpu} in {DATA.name}", file=sys.stderr)
            return 1
        bad = [f"{hist}: {case}: {k}" for hist in HISTORIES for case, h in saved[cpu][hist].items() for k in h
               if now[hist].get(case, {}).get(k) != h[k]]
        n = sum(len(v) for v in saved[cpu].values())
        print(f"{cpu}: {n} images ({', '.join(HISTORIES)}) x 3 hashes, {len(bad)} differ, thread counts "
              f"{'agree' if not disagree else 'DISAGREE'}" + "".join(f"\n  {b}" for b in bad))
        return 1 if bad or disagree else 0
    if disagree:
        print("golden_hashes: nothing written (thread counts disagree)", file=sys.stderr)
        return 1
    saved[cpu] = now
    DATA.write_text(json.dumps(saved, indent=1, sort_keys=True) + "\n")
    print(f"wrote {sum(len(v) for v in now.values())} images ({len(now)} histories) for {cpu} into {DATA}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
