"""Writing frames to a movie: MP4 (H.264) through imageio-ffmpeg, or an animated GIF when MP4
is unavailable (no imageio-ffmpeg / ffmpeg binary, or ``WARPSPH_RENDER_NO_MP4=1``).

Files are written under a temporary name in the target folder and renamed when complete, so an
interrupted render never leaves a truncated movie under the final name.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

import numpy as np

from render.errors import RenderOutputError, writing

NO_MP4_ENV = "WARPSPH_RENDER_NO_MP4"


def mp4_available() -> bool:
    """True when imageio-ffmpeg and its ffmpeg binary are usable and MP4 is not switched off."""
    if os.environ.get(NO_MP4_ENV, "").strip() not in ("", "0"):
        return False
    try:
        import imageio_ffmpeg

        return Path(imageio_ffmpeg.get_ffmpeg_exe()).exists()
    except Exception:  # ImportError, or RuntimeError when no binary is found
        return False


def resolve_movie_path(path: Path) -> tuple[Path, str]:
    """(path actually written, 'mp4' or 'gif'): an .mp4 becomes .gif when MP4 is unavailable."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".gif":
        return path, "gif"
    if suffix == ".mp4":
        return (path, "mp4") if mp4_available() else (path.with_suffix(".gif"), "gif")
    raise ValueError(f"movie file must end in .mp4 or .gif, got {path.name!r}")


def partial_path(path: Path) -> Path:
    """The name a movie is written under until it is complete: .STEM.partial.SUFFIX beside it."""
    return path.with_name(f".{path.stem}.partial{path.suffix}")


class MovieWriter:
    """``with MovieWriter(path, fps, size) as mw: mw.append(rgb)``; renamed onto ``path`` on success."""

    def __init__(self, path, fps: float, size: tuple[int, int], fmt: str | None = None, quality: float = 7.0):
        self.path = Path(path)
        self.fmt = fmt or self.path.suffix.lower().lstrip(".")
        if self.fmt not in ("mp4", "gif"):
            raise ValueError(f"unknown movie format {self.fmt!r}")
        self.fps = float(fps)
        self.size = (int(size[0]), int(size[1]))
        self.quality = quality
        self.count = 0
        self._tmp = partial_path(self.path)
        self._gen = None
        self._gif = None

    def __enter__(self):
        with writing(self.path):
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if self.fmt == "mp4":
                import imageio_ffmpeg

                self._gen = imageio_ffmpeg.write_frames(
                    str(self._tmp),
                    self.size,
                    fps=self.fps,
                    codec="libx264",
                    quality=self.quality,
                    pix_fmt_in="rgb24",
                    pix_fmt_out="yuv420p",
                    macro_block_size=1,
                    output_params=["-movflags", "+faststart"],
                    ffmpeg_log_level="error",
                )
                self._gen.send(None)  # start ffmpeg
            else:
                import imageio.v3 as iio

                self._gif = iio.imopen(self._tmp, "w", extension=".gif")
        return self

    def append(self, rgb: np.ndarray) -> None:
        rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
        if rgb.shape != (self.size[1], self.size[0], 3):
            raise ValueError(f"frame shape {rgb.shape} does not match movie size {self.size}")
        if self._gen is not None:
            try:
                self._gen.send(rgb)
            except OSError:  # ffmpeg went away (it could not write, or was killed): a broken pipe
                raise RenderOutputError(f"cannot write {self.path}: {self._why_incomplete()}") from None
        else:
            with writing(self.path):
                self._gif.write(rgb, duration=1000.0 / self.fps, loop=0)
        self.count += 1

    def __exit__(self, exc_type, exc, tb):
        try:
            with writing(self.path):
                if self._gen is not None:
                    self._gen.close()
                    if exc_type is None and self.count > 0:
                        self._check_complete()
                if self._gif is not None:
                    self._gif.close()
        except BaseException:
            if exc_type is None:
                with contextlib.suppress(FileNotFoundError):
                    self._tmp.unlink()
                raise
        if exc_type is None and self.count > 0:
            with writing(self.path):
                os.replace(self._tmp, self.path)
        else:
            with contextlib.suppress(FileNotFoundError):
                self._tmp.unlink()
        return False

    def _check_complete(self) -> None:
        """ffmpeg's exit status is not reported by imageio-ffmpeg: an encoder that stopped early
        (killed by the file-size limit, SIGXFSZ; a full disk) leaves a truncated file and no error.
        Count the frames of the file written (a stream copy, no decoding) against those sent."""
        import imageio_ffmpeg

        try:
            frames, _ = imageio_ffmpeg.count_frames_and_secs(str(self._tmp))
        except (RuntimeError, OSError, ValueError):
            frames = None
        if frames != self.count:
            raise RenderOutputError(f"cannot write {self.path}: {self._why_incomplete()}")

    def _why_incomplete(self) -> str:
        import resource

        limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
        try:
            size = self._tmp.stat().st_size
        except OSError:
            size = 0
        if limit != resource.RLIM_INFINITY and size >= limit:
            return f"File too large (the file-size limit, ulimit -f, is {limit} bytes)"
        return "the movie encoder (ffmpeg) stopped before the movie was complete (disk full, or no permission?)"


def save_png(path: Path, img: np.ndarray) -> None:
    """Write an RGB image as PNG, atomically."""
    import imageio.v3 as iio

    from warpsph.io.atomic import atomic_path

    with writing(path), atomic_path(path) as tmp:
        iio.imwrite(tmp, img, extension=".png")
