"""`animate`: render a turntable with several methods, measure their temporal error, tile and encode it.

One `Renderer` (the mesh loaded once), one frame buffer per method drawn into again and again (`out=`),
the tiled frame composed in one reused buffer and handed to the encoder at once: memory holds a few
frames, whatever the number of frames, unless the frames are kept (`keep_frames`, the API's default).
"""
from __future__ import annotations

import functools
import time
from typing import Iterable

import numpy as np

from ..metrics import level_map
from ..progress import Progress
from .model import Animation
from .motion import check_params, frame_angles, orbit_centre, scene_at
from .strip import StripLayout
from .temporal import TemporalError

#: The methods of an animation when none are given: the crawling highlight, the reference, the paper.
ANIMATE_METHODS = ("gouraud", "phong", "binary:k=2")


def animate(scene=None, methods: Iterable[str] | str | None = ANIMATE_METHODS, frames: int = 72,
            motion: str = "light", degrees: float = 360.0, *, fps: float = 24.0, error: bool = False,
            reference: str = "phong", threads: int | None = None, mesh=None, keep_frames: bool = True,
            output=None, progress: bool | None = None) -> Animation:
    """Render `frames` frames of `scene` turning by `degrees` in all (`motion`: camera, object or light;
    see `animation.motion`) with every method of `methods` (a method list or specs; None: the default
    set of `shadelab compare`), each measured against `reference` (rendered too when not listed).

    error:       add a row of error heat maps against the reference to the tiled frames;
    keep_frames: keep every frame in the Animation (`frames`, `strip`); False keeps only the metrics;
    output:      write the tiled frames to this file while rendering (.mp4, .webp or .gif);
    progress:    a bar on stderr with frames per second (None: only when stderr is a terminal).
    """
    from ..renderer import Renderer, as_scene
    from ..report.driver import distinct_methods
    from ..spans.registry import parse_method
    from ..analytic import turns_into_itself
    from .encode import AnimationWriter, animation_format

    frames, degrees, fps, motion = check_params(frames, degrees, fps, motion)
    order, ref_key, notes = distinct_methods(methods, reference, "animate")
    tiled = [k for k, _ in order]
    if ref_key not in tiled:
        order.append((ref_key, parse_method(reference)))
    if output is not None:
        animation_format(output)
    sc = as_scene(scene)
    layout = StripLayout(tiled, sc.image.width, sc.image.height, reference=ref_key, error=error)
    ref_spec = parse_method(reference)
    ref_spec.params_for(sc)  # SceneError first where the reference cannot draw this scene (truth)
    # light motion: every pixel shows the same surface point; object motion against truth too, where the
    # analytic surface turns into itself (the mesh moves over it: Kuijk & Blake's moving object)
    temporal = motion == "light" or (motion == "object" and ref_spec.name == "truth" and turns_into_itself(sc))
    if not temporal:
        notes.append(f"temporal error not measured: under {motion} motion a pixel shows other surface points "
                     f"from frame to frame (it is measured on light motion, and on object motion against "
                     f"truth for a sphere or torus turning about its axis)")
    angles = frame_angles(frames, degrees)
    errors = {k: TemporalError(temporal) for k in tiled}
    kept = strip = None
    if keep_frames:
        kept = {k: np.empty((frames, sc.image.height, sc.image.width, 3), np.uint8) for k in tiled}
        strip = np.empty((frames, layout.height, layout.width, 3), np.uint8)
    writer = None if output is None else AnimationWriter(output, (layout.width, layout.height), fps)
    buffers: dict = {}
    t_start = time.perf_counter()
    render_s = 0.0
    try:
        with Renderer(sc, mesh=mesh, threads=threads) as r, \
                Progress(frames, "animating", progress, rate_unit="frames/s") as bar:
            loaded_mesh = r.mesh  # loaded once; kept for `Animation.save` to render again
            centre = orbit_centre(sc, loaded_mesh) if motion == "camera" else None
            for t, angle in enumerate(angles):
                sc_t = scene_at(sc, motion, float(angle), centre)
                t0 = time.perf_counter()
                for key, spec in order:  # the images and their coverage: no normal buffer is written
                    buffers[key] = r.render(spec, scene=sc_t, out=buffers.get(key), outputs=("color", "depth"))
                render_s += time.perf_counter() - t0
                rgb = {k: f.rgb8() for k, f in buffers.items()}
                ref = buffers[ref_key]
                levels, outside = {}, {}
                for k in tiled:
                    levels[k] = level_map(rgb[k], rgb[ref_key])
                    errors[k].add(rgb[k], rgb[ref_key], buffers[k].mask & ref.mask, levels[k])
                    if error:
                        outside[k] = ~(buffers[k].mask | ref.mask)
                    if kept is not None:
                        kept[k][t] = rgb[k]
                tiles = layout.compose(rgb, levels, outside)
                if writer is not None:
                    writer.append(tiles)
                if strip is not None:
                    strip[t] = tiles
                elapsed = time.perf_counter() - t_start
                bar.step(f"frame {t + 1}", advance=1, rate=f"{(t + 1) / elapsed:.1f}")
        path = writer.close() if writer is not None else None
    except BaseException:
        if writer is not None:
            writer.abort()
        raise
    total_s = time.perf_counter() - t_start
    metrics = {k: {"canonical": str(spec), **errors[k].result()} for k, spec in order[:len(tiled)]}
    return Animation(
        methods=tiled, reference=ref_key, motion=motion, degrees=degrees, fps=fps, angles=angles.tolist(),
        frame_size=(sc.image.width, sc.image.height), size=(layout.width, layout.height), error=error,
        metrics=metrics, frames=kept, strip=strip, path=path, notes=notes, scene=sc,
        seconds={"render": render_s, "total": total_s, "frames_per_second": frames / total_s if total_s else None},
        _rerender=functools.partial(animate, scene=sc, methods=tiled, frames=frames, motion=motion,
                                    degrees=degrees, fps=fps, error=error, reference=reference, threads=threads,
                                    mesh=loaded_mesh))
