"""A rendered frame: the numpy arrays a user gets back, what was measured making it, and the 8-bit rule.

Every backend returns the same `Frame` with the same `FrameStats`, field for field and meaning for meaning,
so code that reads a frame never asks which backend made it.
"""
from __future__ import annotations

import io
import os
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from .errors import ShadelabError

_F255 = np.float32(255.0)
_HALF = np.float32(0.5)

#: Image formats `Frame.save` writes, by file extension (Pillow's format names).
IMAGE_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".webp": "WEBP", ".tif": "TIFF",
                 ".tiff": "TIFF", ".bmp": "BMP"}


def to_rgb8(color: np.ndarray) -> np.ndarray:
    """round(clamp(c, 0, 1) * 255) per channel, in float32 as GL does (0.3 -> 77, not 76)."""
    c = np.clip(np.asarray(color, dtype=np.float32), np.float32(0.0), np.float32(1.0))
    return np.floor(c * _F255 + _HALF).astype(np.uint8)


def image_format(path: str | Path, what: str = "image") -> str:
    """Pillow's format name for `path`'s extension; ShadelabError naming the path for any other."""
    ext = Path(path).suffix.lower()
    if ext not in IMAGE_FORMATS:
        known = ", ".join(sorted(IMAGE_FORMATS))
        why = f"{ext} is not an image format shadelab writes" if ext else "no file extension"
        raise ShadelabError(f"{what} {path}: {why} (give one of {known})")
    return IMAGE_FORMATS[ext]


def check_output_path(path: str | Path, what: str = "output") -> Path:
    """`path` if a file can be written there: its folder exists and is a folder, `path` is not a folder,
    and the file can really be created (tried: a file made here is removed again, an existing one is left
    as it is). Raises ShadelabError naming the path and the reason; no folder is created."""
    p = Path(path).expanduser()
    if p.is_dir():
        raise ShadelabError(f"{what} {p}: is a directory (give a file name)")
    _check_parent(p, what)
    try:
        fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    except FileExistsError:  # a file to overwrite, or a device such as /dev/stdout
        if not os.access(p, os.W_OK):
            raise ShadelabError(f"{what} {p}: the file exists and is not writable") from None
    except OSError as e:
        raise ShadelabError(f"{what} {p}: cannot write there: {e.strerror or e}") from None
    else:
        from .atomic import pending

        with pending(p):  # a Ctrl-C here must not leave the empty probe behind
            os.close(fd)
            os.unlink(p)
    return p


def check_output_dir(path: str | Path, what: str = "output") -> Path:
    """`path` if a folder of outputs can be written there: an existing folder a file can be created in, or
    a new one that can be created in an existing folder (both tried, and undone: the writer creates the
    folder later). ShadelabError naming the path and the reason otherwise."""
    import tempfile

    p = Path(path).expanduser()
    if p.exists() and not p.is_dir():
        raise ShadelabError(f"{what} {p}: exists and is not a directory")
    if not p.exists():
        _check_parent(p, what)
    try:
        if p.exists():
            with tempfile.TemporaryFile(dir=p):
                pass
        else:
            p.mkdir()
            p.rmdir()
    except OSError as e:
        raise ShadelabError(f"{what} {p}: cannot write there: {e.strerror or e}") from None
    return p


def _check_parent(p: Path, what: str) -> None:
    """The folder `p` would be written in exists and is a folder (a missing one is the user's to create,
    as in most tools; the message says which part is missing)."""
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.exists():
        missing = parent
        while not missing.parent.exists() and missing.parent != missing:
            missing = missing.parent
        if missing.parent.exists() and not missing.parent.is_dir():
            raise ShadelabError(f"{what} {p}: {missing.parent} is a file, not a folder")
        raise ShadelabError(f"{what} {p}: folder {missing} does not exist")
    if not parent.is_dir():
        raise ShadelabError(f"{what} {p}: {parent} is a file, not a folder")


#: What a frame can hold. A caller asks for the part it uses (`render(..., outputs=...)`): the image alone
#: (render, animate, the viewer's shaded view) spares the normal buffer's 12 bytes per pixel.
OUTPUTS = frozenset({"color", "normal", "depth"})


def check_outputs(outputs) -> frozenset:
    """The outputs asked for (None: all of OUTPUTS); ShadelabError naming an unknown one, or a set without
    "color"."""
    if outputs is None:
        return OUTPUTS
    if isinstance(outputs, str):
        outputs = [o.strip() for o in outputs.split(",") if o.strip()]
    try:
        got = frozenset(outputs)
    except TypeError:
        raise ShadelabError(f"outputs: give a set of {', '.join(sorted(OUTPUTS))}, got {outputs!r}") from None
    bad = sorted(str(o) for o in got - OUTPUTS)
    if bad or "color" not in got:
        why = f"unknown {', '.join(bad)}" if bad else "color is always drawn"
        raise ShadelabError(f"outputs: {why}; give some of {', '.join(sorted(OUTPUTS))} including color")
    return got


@dataclass
class StageSeconds:
    """Wall-clock seconds of one frame's stages (0.0 for a stage a backend does not have)."""

    load: float = 0.0          # mesh loading (0 when an already loaded mesh was passed)
    setup: float = 0.0         # software: vertex stage, clipping, triangle setup, binning; GL: upload, programs
    raster_shade: float = 0.0  # rasterizing, the span method and lighting (GL: draw + glFinish)
    readback: float = 0.0      # GL: reading the framebuffers back into numpy
    total: float = 0.0         # all of the above, from the call to the returned Frame


@dataclass
class ThreadSeconds:
    """Thread time of a frame's stages, summed over the threads that ran them (software backend).

    Measured inside the band kernel with the CPU's time-stamp counter at each stage boundary
    (`shadelab.clock`), so a stage's time is where it ran, not found by elimination. `setup` is the wall
    time of the vertex stage, clipping, triangle setup and binning (their own kernels, before the bands).
    The span method's own work is `method` (fill + normalize + light); `raster` is what every method pays
    alike inside the bands (visibility: row spans and the depth test; span_setup: the runs each triangle
    wins and their attributes; write: the row's outputs)."""

    setup: float = 0.0
    visibility: float = 0.0
    span_setup: float = 0.0
    fill: float = 0.0
    normalize: float = 0.0
    light: float = 0.0
    write: float = 0.0

    @property
    def method(self) -> float:
        return self.fill + self.normalize + self.light

    @property
    def raster(self) -> float:
        return self.visibility + self.span_setup + self.write


@dataclass
class FrameStats:
    """What a backend measured while making a frame; the same fields and meanings for every backend.

    triangles:       triangles submitted (the mesh's faces after triangulation and degenerate removal);
    triangles_drawn: of those, how many own at least one pixel of the image (won the depth test there);
    pixels_shaded:   covered pixels, i.e. `Frame.mask.sum()` (each is lit once, whatever the overdraw);
    threads:         threads the backend rasterized with (None: the driver's default, e.g. llvmpipe's);
    thread_seconds:  each stage's thread time (`ThreadSeconds`; None where a backend cannot measure it);
    method_ns_per_px: the span method's own thread time (fill, normalisation, lighting) per shaded pixel,
                     the figure to compare methods by (the frame's wall time mostly measures the raster).

    `to_dict` (what `--stats-json` writes) has the same keys for every backend, `STATS_KEYS`, with None
    (JSON null) where a backend cannot measure a value; docs/stats.md says which are null where, and why.
    """

    backend: str
    method: str
    width: int
    height: int
    triangles: int
    triangles_drawn: int
    pixels_shaded: int
    threads: int | None
    degenerate_skipped: int = 0
    normals_recomputed: int = 0
    device: str = ""
    seconds: StageSeconds = field(default_factory=StageSeconds)
    thread_seconds: ThreadSeconds | None = None

    def _ns_per_px(self, part: str) -> float | None:
        ts = self.thread_seconds
        if ts is None or not self.pixels_shaded:
            return None
        return getattr(ts, part) * 1e9 / self.pixels_shaded

    @property
    def method_ns_per_px(self) -> float | None:
        """The span method's own thread time (fill + normalise + light) per shaded pixel."""
        return self._ns_per_px("method")

    @property
    def raster_ns_per_px(self) -> float | None:
        """Thread time of the work every method pays alike inside the bands, per shaded pixel."""
        return self._ns_per_px("raster")

    def to_dict(self) -> dict:
        """The stats as plain values, with every key of `STATS_KEYS`: a value the backend could not measure
        is None (a backend without stage thread times: `thread_seconds` with every stage None)."""
        d = asdict(self)
        if self.thread_seconds is not None:
            d["thread_seconds"].update(method=self.thread_seconds.method, raster=self.thread_seconds.raster)
        else:
            d["thread_seconds"] = dict.fromkeys(THREAD_SECONDS_KEYS)
        d["method_ns_per_px"] = self.method_ns_per_px
        d["raster_ns_per_px"] = self.raster_ns_per_px
        return d


#: The keys of `FrameStats.to_dict()["thread_seconds"]`: each stage, then the sums `method` and `raster`.
THREAD_SECONDS_KEYS = tuple(f.name for f in fields(ThreadSeconds)) + ("method", "raster")
#: Every key `FrameStats.to_dict()` writes, for every backend (nested ones as "seconds.load").
STATS_KEYS = tuple(
    [k for f in fields(FrameStats) for k in (
        [f"seconds.{g.name}" for g in fields(StageSeconds)] if f.name == "seconds" else
        [f"thread_seconds.{t}" for t in THREAD_SECONDS_KEYS] if f.name == "thread_seconds" else [f.name])]
    + ["method_ns_per_px", "raster_ns_per_px"])


@dataclass
class Redraw:
    """What a backend leaves in a `Frame` so that drawing into it again (`out=`) need not rewrite it whole:
    per row, the pixels [x0, x1) that may differ from `background` (`extents`, (H, 2) int64), and whether
    that draw wrote the normal buffer (`normals`)."""

    extents: np.ndarray
    background: tuple
    normals: bool

    def extents_for(self, background: tuple, normals: bool) -> np.ndarray | None:
        """The extents a draw with `background` (and `normals`) may rely on, or None when it must write
        every row whole: another background, or normals asked for where the last draw left none (the
        normal buffer may then hold an older frame's normals anywhere)."""
        if self.background != background or (normals and not self.normals):
            return None
        return self.extents


@dataclass
class Frame:
    """One rendered image and what was measured while making it.

    color:  (H, W, 3) float32 linear RGB, clamped to [0, 1], background where nothing is drawn.
    depth:  (H, W) float32 window depth in [0, 1], 1.0 where empty.
    mask:   (H, W) bool, True where a triangle covers the pixel.
    normal: (H, W, 3) float32 unit normals used for shading (methods that interpolate normals), else 0.
    stats:  a `FrameStats`.
    """

    color: np.ndarray
    depth: np.ndarray
    mask: np.ndarray
    normal: np.ndarray
    method: str = "phong"
    stats: FrameStats | None = None
    #: what the last draw left for the next one into this frame (`out=`); None: redraw it whole
    redraw: "Redraw | None" = field(default=None, repr=False, compare=False)

    @property
    def width(self) -> int:
        return int(self.color.shape[1])

    @property
    def height(self) -> int:
        return int(self.color.shape[0])

    def rgb8(self) -> np.ndarray:
        """(H, W, 3) uint8 image by the 8-bit rule of SCENE.md."""
        return to_rgb8(self.color)

    def save(self, path: str | Path) -> Path:
        """Write the 8-bit image in the format its extension names (.png, .jpg, .webp, .tif, .bmp).

        The folder must exist (it is not created); an unknown extension is an error, never a PNG under
        another name."""
        from PIL import Image

        p = check_output_path(path, "image")
        fmt = image_format(p)
        opts = {"quality": 95} if fmt in ("JPEG", "WEBP") else {}
        from .atomic import write_atomic

        rgb = self.rgb8()
        try:  # under a temporary name, renamed when whole: a stopped save leaves no partial image
            write_atomic(p, lambda tmp: Image.fromarray(rgb).save(tmp, format=fmt, **opts))
        except OSError as e:
            raise ShadelabError(f"image {p}: cannot write: {e.strerror or e}") from None
        return p

    def _repr_png_(self) -> bytes:
        """Jupyter shows a Frame as its image."""
        from PIL import Image

        buf = io.BytesIO()
        Image.fromarray(self.rgb8()).save(buf, format="PNG")
        return buf.getvalue()

    def __repr__(self) -> str:
        return f"Frame(method={self.method!r}, size={self.width}x{self.height}, pixels={int(self.mask.sum())})"
