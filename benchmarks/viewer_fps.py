"""Frames per second that reach a client of `shadelab view` over its WebSocket while it orbits the scene.

    python benchmarks/viewer_fps.py                      # default scene, 512x512, png, 5 s per mode
    python benchmarks/viewer_fps.py examples/bunny.json --size 512 --format jpeg --seconds 10 --json out.json
    python benchmarks/viewer_fps.py --threads 1                     # the server renders on one thread
    python benchmarks/viewer_fps.py --url ws://127.0.0.1:8765/ws   # a server that is already running

It starts the real command (`python -m shadelab view --port 0 --no-browser`) unless --url is given, warms
it up, then measures two ways of asking:
  stream:   requests sent at --rate per second (a dragging mouse sends 60-120), azimuth +1 degree each, as
            the page does; the server draws only the newest (latest wins), so it never idles. This is the
            figure the viewer's speed target is about.
  lockstep: the next request only when the previous frame has arrived (round trip included).
  render:   for scale, the same orbit drawn by `shadelab.Renderer` alone in this process (into one frame
            with out=, no encoding, no socket), right before the two modes.
Per mode it prints frames received per second, the server's render, encode and whole-request times (medians), the
request-to-frame latency and how many requests the server skipped. The client does not decode images
unless --decode (on 2 cores its decoding takes time from the server); it checks each image's signature.
Timings on a shared machine are noisy: the load average at the start is printed with the results.
"""
from __future__ import annotations

import argparse
import asyncio
import json
import os
import re
import statistics
import subprocess
import sys
import time

SIGNATURES = {"png": b"\x89PNG", "jpeg": b"\xff\xd8", "webp": b"RIFF"}


def start_server(scene: str | None, threads: int | None) -> tuple[subprocess.Popen, str]:
    cmd = [sys.executable, "-m", "shadelab", "view", "--port", "0", "--no-browser"] + ([scene] if scene else [])
    if threads is not None:
        cmd += ["--threads", str(threads)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    m = re.search(r"http://(\S+?)/", line)
    if not m:
        proc.kill()
        sys.exit(f"viewer_fps: the server did not start: {line}{proc.stderr.read()}")
    return proc, f"ws://{m.group(1)}/ws"


class Client:
    """Reads (stats, image) pairs off the socket and records them."""

    def __init__(self, ws, fmt: str, decode: bool):
        self.ws, self.fmt, self.decode = ws, fmt, decode
        self.frames: list[dict] = []
        self.sent: dict[int, float] = {}
        self.arrived = asyncio.Event()

    async def read(self):
        meta = None
        async for msg in self.ws:
            if isinstance(msg, str):
                m = json.loads(msg)
                if m["type"] == "frame":
                    meta = m
                elif m["type"] == "error":
                    raise RuntimeError(f"server error: {m['error']}")
                continue
            if meta is None:
                raise RuntimeError("an image arrived without its stats message")
            if not msg.startswith(SIGNATURES[self.fmt]):
                raise RuntimeError(f"frame {meta['id']} is not a {self.fmt} image")
            if self.decode:
                import io

                from PIL import Image

                Image.open(io.BytesIO(msg)).load()
            meta["received"] = time.perf_counter()
            meta["latency_ms"] = (meta["received"] - self.sent[meta["id"]]) * 1e3
            self.frames.append(meta)
            meta = None
            self.arrived.set()

    def request(self, rid: int, size: int) -> dict:
        self.sent[rid] = time.perf_counter()
        return {"id": rid, "method": "phong", "azimuth": float(rid % 360), "width": size, "height": size,
                "format": self.fmt}


async def run_mode(client: Client, mode: str, seconds: float, rate: float, size: int, first_id: int) -> dict:
    client.frames.clear()
    rid = first_id
    t0 = time.perf_counter()
    if mode == "stream":
        while time.perf_counter() - t0 < seconds:
            await client.ws.send(json.dumps(client.request(rid, size)))
            rid += 1
            await asyncio.sleep(1.0 / rate)
    else:
        while time.perf_counter() - t0 < seconds:
            client.arrived.clear()
            await client.ws.send(json.dumps(client.request(rid, size)))
            rid += 1
            await client.arrived.wait()
    t_end = time.perf_counter()
    await asyncio.sleep(0.5)  # the frame in flight is not counted: only those that arrived in the window
    got = [f for f in client.frames if f["received"] <= t_end]
    span = t_end - t0

    def med(key):
        return statistics.median(f[key] for f in got) if got else None

    return {"mode": mode, "seconds": span, "requests": rid - first_id, "frames": len(got),
            "fps": len(got) / span, "render_ms_median": med("ms"), "encode_ms_median": med("encode_ms"),
            "server_ms_median": med("server_ms"),
            "latency_ms_median": med("latency_ms"), "replaced": sum(f["replaced"] for f in got),
            "bytes_median": med("bytes"), "next_id": rid}


def bare_render(scene_path: str | None, size: int, threads: int | None, frames: int = 30) -> dict:
    """Frames per second of the renderer alone on the same orbit (median frame time)."""
    import shadelab
    from shadelab.scene.framing import orbit

    scene = (shadelab.load_scene(scene_path) if scene_path else shadelab.default_scene()).with_image_size(size, size)
    cam = scene.camera
    with shadelab.Renderer(scene, threads=threads) as r:
        frame = r.render("phong")
        times = []
        for i in range(frames):
            sc = scene.with_camera(eye=orbit(cam.eye, cam.target, float(i), 0.0, up=cam.up))
            times.append(r.render("phong", scene=sc, out=frame).stats.seconds.total)
    med = statistics.median(times)
    return {"mode": "render", "frames": frames, "frame_ms_median": med * 1e3, "fps": 1.0 / med}


async def bench(url: str, args) -> dict:
    from websockets.asyncio.client import connect

    async with connect(url, max_size=None, compression=None) as ws:
        client = Client(ws, args.format, args.decode)
        reader = asyncio.create_task(client.read())
        for rid in range(1, 6):  # warm-up: kernels loaded, buffers made, the ops count started
            client.arrived.clear()
            await ws.send(json.dumps(client.request(rid, args.size)))
            await client.arrived.wait()
        results, rid = [], 100
        for mode in ("stream", "lockstep"):
            r = await run_mode(client, mode, args.seconds, args.rate, args.size, rid)
            rid = r.pop("next_id") + 10
            results.append(r)
        reader.cancel()
    return {"url": url, "size": args.size, "format": args.format, "rate": args.rate, "decode": args.decode,
            "threads": args.threads or "server default",
            "cpus": os.cpu_count(), "load_average_at_start": os.getloadavg(), "modes": results}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", help="scene file (default: the built-in teapot)")
    ap.add_argument("--url", help="ws:// URL of a running viewer (default: start one)")
    ap.add_argument("--size", type=int, default=512, help="frame width and height (default 512)")
    ap.add_argument("--format", choices=tuple(SIGNATURES), default="png")
    ap.add_argument("--seconds", type=float, default=5.0, help="seconds per mode (default 5)")
    ap.add_argument("--rate", type=float, default=120.0, help="requests per second in stream mode (default 120)")
    ap.add_argument("--threads", type=int, help="render threads of the server (default: its own, all cores but "
                                                "one)")
    ap.add_argument("--decode", action="store_true", help="decode every image in the client (Pillow)")
    ap.add_argument("--json", help="write the results as JSON to this file")
    args = ap.parse_args()
    from shadelab.cli.view import default_threads

    load = os.getloadavg()
    threads = args.threads or default_threads()
    bare = bare_render(args.scene, args.size, threads) if args.url is None else None
    proc = None
    url = args.url
    if url is None:
        proc, url = start_server(args.scene, args.threads)
    try:
        res = asyncio.run(bench(url, args))
    finally:
        if proc is not None:
            proc.terminate()
            proc.wait(timeout=10)
    res["render_alone"] = bare
    print(f"viewer_fps: {args.size}x{args.size} {args.format}, {res['cpus']} cpus, {threads} render thread(s), "
          f"load average at start {load[0]:.2f}")
    if bare:
        print(f"  render   {bare['fps']:6.1f} frames/s (the renderer alone: {bare['frame_ms_median']:.1f} ms per "
              f"frame, median of {bare['frames']})")
    for r in res["modes"]:
        print(f"  {r['mode']:8s} {r['fps']:6.1f} frames/s ({r['frames']} in {r['seconds']:.1f} s, "
              f"{r['requests']} requests, {r['replaced']} replaced); server: render {r['render_ms_median']:.1f} ms, "
              f"encode {r['encode_ms_median']:.1f} ms, in all {r['server_ms_median']:.1f} ms; request to frame "
              f"{r['latency_ms_median']:.1f} ms (medians)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=1)


if __name__ == "__main__":
    main()
