"""Frames per second that reach `shadelab.widget`'s front end over the widget's comm while it orbits, and how
long the first frame takes after the widget's cell runs.

    python benchmarks/widget_fps.py                          # default teapot, 512x512, png, 5 s of orbiting
    python benchmarks/widget_fps.py --size 512 --seconds 10 --rate 120 --json out.json
    python benchmarks/widget_fps.py --threads 1              # the kernel renders on one thread

It starts a real IPython kernel (jupyter_client, the kernel JupyterLab would start) and plays the widget's
front end on the kernel's own wire protocol: it runs the cells, waits for the widget's display, then sends
view requests as the widget's JavaScript does (custom comm messages) and reads the frames back (a comm
message each, the image as a binary buffer). Nothing is decoded (as in viewer_fps.py: on 2 cores the
client's decoding would take time from the kernel); each image's PNG signature is checked.

  first frame: timed from the moment the widget's cell `w = shadelab.widget(None, size=...); w` is sent to
               the first frame's arrival (the front end asks for it when the widget is displayed), on a
               warm kernel cache ($SHADELAB_CACHE_DIR holds the compiled kernels: the script makes sure),
               in a fresh kernel whose earlier cell ran
                 session: `import shadelab; shadelab.render(None, "phong")` at 64 px (the widget's method
                        has drawn before in this kernel, as in the tour: what the widget itself costs);
                 warm:  `import shadelab; shadelab.render(None, "gouraud")` (shadelab has drawn something
                        before; the widget's phong kernel loads from the cache in its cell);
                 fresh: `import shadelab` only (numba and every kernel load in the widget's cell).
  stream:      requests at --rate per second (a dragging mouse sends 60-120), azimuth +1 degree each, at
               full size; the kernel draws only the newest (latest wins), so it never idles.
The load average at the start is printed with the results: timings on a shared machine are noisy.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

from jupyter_client.manager import start_new_kernel

WIDGET_MIME = "application/vnd.jupyter.widget-view+json"


class Front:
    """The widget's front end, on a kernel client's channels."""

    def __init__(self, kc):
        self.kc = kc
        self.comm_id = None
        self.frames: list[tuple[float, dict, int]] = []  # (arrival, stats, image bytes)

    def execute(self, code: str) -> str:
        return self.kc.execute(code)

    def until(self, pred, timeout: float):
        """Read iopub until `pred(msg)` is true (returns that msg), recording every frame on the way."""
        deadline = time.perf_counter() + timeout
        while True:
            left = deadline - time.perf_counter()
            if left <= 0:
                raise TimeoutError("widget_fps: the kernel did not answer in time")
            try:
                msg = self.kc.get_iopub_msg(timeout=left)
            except Exception:  # noqa: BLE001 - queue.Empty
                continue
            self._note(msg)
            if msg["msg_type"] == "error":
                sys.exit("widget_fps: a cell failed: " + "\n".join(msg["content"]["traceback"]))
            if pred(msg):
                return msg

    def _note(self, msg) -> None:
        if msg["msg_type"] != "comm_msg" or msg["content"]["comm_id"] != self.comm_id:
            return
        data = msg["content"]["data"]
        if data.get("method") == "custom" and data["content"].get("type") == "frame":
            image = msg["buffers"][0]
            assert bytes(image[:4]) == b"\x89PNG", "not a PNG"
            self.frames.append((time.perf_counter(), data["content"], len(image)))

    def request(self, **req) -> None:
        content = {"comm_id": self.comm_id, "data": {"method": "custom", "content": {"type": "request",
                                                                                      "request": req}}}
        self.kc.shell_channel.send(self.kc.session.msg("comm_msg", content))

    def widget_shown(self, msg) -> bool:
        """The cell's output shows the widget: note its model (the comm), as the widget manager does."""
        if msg["msg_type"] in ("execute_result", "display_data") and WIDGET_MIME in msg["content"]["data"]:
            self.comm_id = msg["content"]["data"][WIDGET_MIME]["model_id"]
            return True
        return False


EARLIER = {"session": 'import shadelab\nshadelab.render(shadelab.default_scene().with_image_size(64, 64), "phong")',
           "warm": 'import shadelab\nshadelab.render(shadelab.default_scene().with_image_size(64, 64), "gouraud")',
           "fresh": "import shadelab"}


def first_frame(size: int, threads, earlier: str) -> dict:
    """Seconds from sending the widget's cell to its first frame, in a fresh kernel after `earlier`."""
    km, kc = start_new_kernel(kernel_name="python3")
    try:
        front = Front(kc)
        front.execute(EARLIER[earlier])
        front.until(lambda m: m["msg_type"] == "status" and m["content"]["execution_state"] == "idle", 300)
        code = f"w = shadelab.widget(None, size={size}, threads={threads})\nw"
        t0 = time.perf_counter()
        front.execute(code)
        front.until(front.widget_shown, 120)
        shown = time.perf_counter() - t0
        front.request(id=1, method="phong", azimuth=0, elevation=0, width=size, height=size, view="shaded",
                      format="png")
        front.until(lambda m: bool(front.frames), 120)
        return {"seconds": front.frames[0][0] - t0, "widget_shown_s": shown,
                "render_ms": front.frames[0][1]["ms"]}
    finally:
        kc.stop_channels()
        km.shutdown_kernel(now=True)


def stream(size: int, threads, seconds: float, rate: float) -> dict:
    km, kc = start_new_kernel(kernel_name="python3")
    try:
        front = Front(kc)
        front.execute(f"import shadelab\nw = shadelab.widget(None, size={size}, threads={threads})\nw")
        front.until(front.widget_shown, 300)
        base = dict(method="phong", elevation=0, width=size, height=size, view="shaded", format="png")
        front.request(id=0, azimuth=0, **base)  # warm-up: the kernels load
        front.until(lambda m: bool(front.frames), 300)
        front.frames.clear()
        sent, i, t_start = {}, 0, time.perf_counter()
        next_at = t_start
        while (now := time.perf_counter()) - t_start < seconds:
            if now >= next_at:
                i += 1
                sent[i] = now
                front.request(id=i, azimuth=float(i % 360), **base)
                next_at += 1.0 / rate
            try:
                front.until(lambda m: True, max(1e-4, next_at - time.perf_counter()))
            except TimeoutError:
                pass
        elapsed = time.perf_counter() - t_start
        got = [(t, m, n) for t, m, n in front.frames if t - t_start <= elapsed]
        return {"frames": len(got), "seconds": elapsed, "fps": len(got) / elapsed, "requests": i,
                "replaced": sum(m["replaced"] for _, m, _ in got),
                "render_ms_median": statistics.median(m["ms"] for _, m, _ in got),
                "encode_ms_median": statistics.median(m["encode_ms"] for _, m, _ in got),
                "server_ms_median": statistics.median(m["server_ms"] for _, m, _ in got),
                "latency_ms_median": statistics.median((t - sent[m["id"]]) * 1e3 for t, m, _ in got),
                "bytes_median": statistics.median(n for _, _, n in got)}
    finally:
        kc.stop_channels()
        km.shutdown_kernel(now=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--rate", type=float, default=120.0, help="requests per second while orbiting")
    ap.add_argument("--threads", type=int, default=None, help="the kernel's render threads (default: all)")
    ap.add_argument("--first-runs", type=int, default=3, help="fresh kernels timed for the first frame")
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args()

    import shadelab

    for m in ("phong", "gouraud"):  # the kernel cache is warm
        shadelab.render(shadelab.default_scene().with_image_size(64, 64), m)
    load = os.getloadavg()
    print(f"load average at the start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; {os.cpu_count()} cores")
    first = {k: [first_frame(args.size, args.threads, k) for _ in range(args.first_runs)] for k in EARLIER}
    for k, runs in first.items():
        print(f"first frame, {k} kernel: " + ", ".join(f"{r['seconds']:.3f} s" for r in runs)
              + f"  (widget shown after {statistics.median(r['widget_shown_s'] for r in runs):.3f} s, median)")
    s = stream(args.size, args.threads, args.seconds, args.rate)
    print(f"stream at {args.size}x{args.size}, {args.rate:g} requests/s: {s['fps']:.1f} frames/s reach the "
          f"front end ({s['frames']} in {s['seconds']:.1f} s, {s['replaced']} requests replaced); render "
          f"{s['render_ms_median']:.1f} ms, encode {s['encode_ms_median']:.1f} ms, whole request "
          f"{s['server_ms_median']:.1f} ms, request to frame {s['latency_ms_median']:.1f} ms (medians), "
          f"{s['bytes_median'] / 1e3:.0f} kB a frame")
    out = {"size": args.size, "threads": args.threads, "rate": args.rate, "load_average": load,
           "cpu_count": os.cpu_count(), "first_frame": first, "stream": s,
           "shadelab": shadelab.__version__}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
