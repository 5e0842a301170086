"""The one bench scene a benchmark script measures (`shadelab.bench.suites.MESH_SCENES` by name), or the
reason it cannot: shared by busy_core.py, frame_timing.py and gl_targets.py."""
from __future__ import annotations

import sys


def bench_scene(name: str, prog: str):
    """The BenchScene called `name`; prints why not (prefixed `prog`) and exits 2 when it cannot load."""
    from shadelab.bench.suites import load_scenes

    scenes, skipped = load_scenes(False, names=[name])
    if not scenes:
        print(f"{prog}: {'; '.join(skipped) or name + ' not found'}", file=sys.stderr)
        raise SystemExit(2)
    return scenes[0]
