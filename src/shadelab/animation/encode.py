"""Animation files, the format by extension, written frame by frame as the frames are rendered.

- `.mp4`:  H.264 (yuv420p, CRF 18) through imageio-ffmpeg, whose wheel ships an ffmpeg binary; frames
  are piped to ffmpeg as they come, so memory holds a frame or two and ffmpeg's own buffers;
- `.webp`: animated WebP through the same ffmpeg (libwebp): Pillow's WebP writer takes the whole list
  of frames at once, which would hold every frame in memory;
- `.gif`:  Pillow (each frame quantised to its own 256 colours, no dithering, so the dither pattern
  cannot crawl). Pillow writes a GIF only when it has every frame, so the writer keeps each as it comes
  as an 8-bit palette image: one byte a pixel and frame, a third of the RGB frames.

The file is written beside the target under a temporary name and renamed when complete: a failed or
interrupted run leaves no half-written animation.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from ..atomic import PENDING
from ..errors import ShadelabError
from ..frame import check_output_path

#: Extension -> what it is written as.
ANIMATION_FORMATS = {".mp4": "MP4 (H.264)", ".webp": "animated WebP", ".gif": "GIF"}
MP4_CRF = 18
#: x264's preset: the encoder shares the cores with the renderer. 72 frames of the default 3-tile animation
#: (1552x544) on the 2-core VM: superfast 1.1-1.8 s and 0.53 MB, veryfast 2.3-3.0 s and 0.28 MB.
MP4_PRESET = "superfast"
WEBP_QUALITY = 90


def animation_format(path) -> str:
    """The extension of `path` if shadelab writes animations in it; ShadelabError naming it otherwise."""
    ext = Path(path).suffix.lower()
    if ext not in ANIMATION_FORMATS:
        what = f"extension {ext!r}" if ext else "no extension"
        raise ShadelabError(f"{path}: {what} is not an animation format shadelab writes "
                            f"({', '.join(sorted(ANIMATION_FORMATS))})")
    return ext


class AnimationWriter:
    """`with AnimationWriter(path, (width, height), fps) as w: w.append(frame)` for (H, W, 3) uint8
    frames of that size; the file appears at `path` when the block ends without an error."""

    def __init__(self, path, size: tuple[int, int], fps: float):
        self.ext = animation_format(path)
        self.path = check_output_path(path, "animation")
        self.size, self.fps = (int(size[0]), int(size[1])), float(fps)
        self.frames = 0
        fd, tmp = tempfile.mkstemp(prefix=f".{self.path.stem}-", suffix=self.ext, dir=self.path.parent)
        PENDING.add(tmp)  # removed by the command line's Ctrl-C handler if the process is stopped
        os.close(fd)
        self._tmp = Path(tmp)
        self._gif: list = []
        self._ffmpeg = None  # started by the first frame

    def _start_ffmpeg(self):
        import imageio_ffmpeg

        if self.ext == ".mp4":
            codec, params = "libx264", ["-crf", str(MP4_CRF), "-preset", MP4_PRESET, "-movflags", "+faststart"]
        else:
            codec, params = "libwebp_anim", ["-loop", "0", "-quality", str(WEBP_QUALITY), "-lossless", "0"]
        gen = imageio_ffmpeg.write_frames(str(self._tmp), self.size, fps=self.fps, codec=codec, quality=None,
                                          pix_fmt_out="yuv420p", macro_block_size=1, output_params=params,
                                          ffmpeg_log_level="error")
        gen.send(None)
        return gen

    def append(self, frame: np.ndarray) -> None:
        if frame.shape != (self.size[1], self.size[0], 3) or frame.dtype != np.uint8:
            raise ShadelabError(f"animation: frame of shape {frame.shape} {frame.dtype}, expected "
                                f"{(self.size[1], self.size[0], 3)} uint8")
        if self.ext != ".gif":
            try:
                if self._ffmpeg is None:
                    self._ffmpeg = self._start_ffmpeg()
                self._ffmpeg.send(np.ascontiguousarray(frame))
            except (OSError, RuntimeError) as exc:
                raise ShadelabError(f"animation {self.path}: ffmpeg failed: {str(exc).splitlines()[0]}") from None
        else:
            from PIL import Image

            self._gif.append(Image.fromarray(frame).quantize(256, method=Image.Quantize.MEDIANCUT,
                                                             dither=Image.Dither.NONE))
        self.frames += 1

    def close(self) -> Path:
        """Finish the file and move it to `path`."""
        if not self.frames:
            self.abort()
            raise ShadelabError(f"animation {self.path}: no frames to write")
        try:
            if self._ffmpeg is not None:
                gen, self._ffmpeg = self._ffmpeg, None
                try:
                    gen.close()
                except (OSError, RuntimeError) as exc:
                    raise ShadelabError(f"animation {self.path}: ffmpeg failed: "
                                        f"{str(exc).splitlines()[0]}") from None
            elif self._gif:
                first, *rest = self._gif
                self._gif = []
                try:
                    first.save(self._tmp, format="GIF", save_all=True, append_images=rest,
                               duration=round(1000 / self.fps), loop=0, optimize=False)
                except OSError as exc:
                    raise ShadelabError(f"animation {self.path}: cannot write: {exc.strerror or exc}") from None
            os.chmod(self._tmp, 0o666 & ~_umask())  # as an ordinary new file (mkstemp's is private)
            os.replace(self._tmp, self.path)
        finally:
            self._tmp.unlink(missing_ok=True)
            PENDING.discard(str(self._tmp))
        return self.path

    def abort(self) -> None:
        """Stop without writing `path` (the temporary file is removed)."""
        if self._ffmpeg is not None:
            gen, self._ffmpeg = self._ffmpeg, None
            try:
                gen.close()
            except (OSError, RuntimeError):
                pass
        self._gif = []
        self._tmp.unlink(missing_ok=True)
        PENDING.discard(str(self._tmp))

    def __enter__(self) -> AnimationWriter:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
