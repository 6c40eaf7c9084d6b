"""Atomic file writes: write to a temporary file in the same folder, flush, fsync, rename.

A crash mid-write leaves either the old file or the new one, never a partial file. A failed
write (full disk, I/O error) removes its temporary file and raises OSError naming the path.
HDF5 files are built in memory (:func:`atomic_hdf5`) and written as plain bytes: HDF5's own
writes, flushes and closes never meet a full disk (which otherwise ends in errors from its
destructors, or a crash).
"""

from __future__ import annotations

import contextlib
import io
import os
import tempfile
from pathlib import Path

#: Temporary files are named .<name>.<random>.tmp next to their target.
TEMP_GLOB = ".*.tmp"


def _commit(tmp: str, path: Path) -> None:
    """fsync the finished temporary file and rename it onto ``path`` (the one place every
    atomic write passes; tests inject disk faults here)."""
    with open(tmp, "rb+") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path next to ``path``; on success it is renamed onto ``path``.

    Use for writers that want a file name (VTK, images): ``with atomic_path(p) as tmp: write(tmp)``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        os.close(fd)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; outputs get the usual permissions
        yield Path(tmp)
        _commit(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.errno is not None and exc.filename is None:
            exc.filename = str(path)  # e.g. ENOSPC from a write(): name the file it was for
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data)


@contextlib.contextmanager
def atomic_hdf5(path: str | os.PathLike, **options):
    """Yield an h5py.File built in memory; on success its bytes are written to ``path`` atomically.

    ``options`` go to h5py.File (e.g. track_order=True).
    """
    import h5py

    buffer = io.BytesIO()
    with h5py.File(buffer, "w", **options) as f:
        yield f
    atomic_write_bytes(path, buffer.getbuffer())


def remove_stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Delete temporary files (TEMP_GLOB) an interrupted run left in ``folder`` and its
    subfolders; returns what was removed."""
    removed = []
    for tmp in sorted(Path(folder).rglob(TEMP_GLOB)):
        if tmp.is_file():
            with contextlib.suppress(OSError):
                tmp.unlink()
                removed.append(tmp)
    return removed
