"""`python -m shadelab.bench.memprobe MESH W H [METHOD] [THREADS]`: one frame's peak memory, as JSON.

Runs in its own process: imports shadelab and warms the renderer up on a tiny teapot (so numba's code is
loaded), records the peak RSS so far (the interpreter, numba and LLVM: `baseline_rss_bytes`), then loads the
mesh, renders the frame, and records the peak again. `ratio` = peak RSS / (mesh arrays + frame buffers);
`ratio_above_baseline` uses the peak minus the baseline. Mesh arrays: positions, normals, faces; frame
buffers: the returned Frame's color, depth, mask and normal.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    from ..mesh import load_mesh_file
    from ..renderer import render
    from ..scene import Scene, default_scene
    from .machine import peak_rss_bytes
    from .suites import MeshScene, frame_bytes, mesh_bytes, mesh_scene

    path, w, h = Path(argv[0]), int(argv[1]), int(argv[2])
    method = argv[3] if len(argv) > 3 else "phong"
    threads = int(argv[4]) if len(argv) > 4 else None
    render(default_scene().with_image_size(32, 32), method, threads=threads)
    base = peak_rss_bytes()
    mesh = load_mesh_file(path, "auto")
    after_load = peak_rss_bytes()
    ms = mesh_scene(path.parent.name) or MeshScene(path.parent.name, str(path), w, h, (0.0, 0.25, 1.0))
    ms = MeshScene(ms.name, ms.rel, w, h, ms.view, ms.zoom, ms.two_lights, ms.shininess)
    scene = Scene.from_dict(ms.scene_dict(path, mesh.bounds()))
    frame = render(scene, method, threads=threads, mesh=mesh)
    peak = peak_rss_bytes()
    mb, fb = mesh_bytes(mesh), frame_bytes(frame)
    # the mesh by its folder and file name: the report is committed, and no machine's path belongs in it
    print(json.dumps({"mesh": f"{path.parent.name}/{path.name}", "size": f"{w}x{h}", "method": method, "threads": threads,
                      "baseline_rss_bytes": base, "after_load_rss_bytes": after_load, "peak_rss_bytes": peak,
                      "mesh_array_bytes": mb, "frame_buffer_bytes": fb,
                      "ratio": peak / (mb + fb), "ratio_above_baseline": (peak - base) / (mb + fb)}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
