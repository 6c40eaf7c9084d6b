"""Atomic file writes: write to a temporary file in the same folder, flush, fsync, rename.

A crash mid-write leaves either the old file or the new one, never a partial file. A failed
write (full disk, I/O error) removes its temporary file and raises OSError naming the path.
HDF5 files are built in memory (:func:`atomic_hdf5`) and written as plain bytes: HDF5's own
writes, flushes and closes never meet a full disk (which otherwise ends in errors from its
destructors, or a crash).

A write may defer its fsync to a :class:`DeferredSync` (a run's per-output files): it is still
renamed into place complete (atomic against a crash of the process), and made durable against
a crash of the machine when the batch is synced, all files at once (one fsync costs ~9 ms on
this machine's disk; a batch of 80 synced side by side ~50 ms).
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import os
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

#: Temporary files are named .<name>.<random>.tmp next to their target (<random>: mkstemp's 8
#: characters; io/run_folder.py removes only these names of warpsph's own files).
TEMP_GLOB = ".*.tmp"


def _commit(tmp: str, path: Path, durable: bool = True) -> None:
    """fsync the finished temporary file (unless its sync is deferred: ``durable=False``) and
    rename it onto ``path`` (the one place every atomic write passes; tests inject disk faults
    here)."""
    if durable:
        _fsync(tmp)
    os.replace(tmp, path)


def _fsync(path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class DeferredSync:
    """Files written with their fsync deferred; :meth:`sync` makes them (and the folders that
    name them) durable together. Sync before anything that vouches for them is written: a
    checkpoint, a summary."""

    def __init__(self):
        self._pending: dict[str, None] = {}  # ordered set of paths

    def add(self, path) -> None:
        self._pending[os.fspath(path)] = None

    def sync(self) -> None:
        """fsync every pending file and its folder, side by side (the file system merges the
        flushes); an OSError names the file it was for."""
        if not self._pending:
            return
        paths = list(self._pending)
        folders = list(dict.fromkeys(os.path.dirname(p) or "." for p in paths))

        def sync_one(path):
            try:
                _fsync(path)
            except OSError as exc:
                exc.filename = exc.filename or path
                raise

        with ThreadPoolExecutor(max_workers=min(32, len(paths))) as pool:
            list(pool.map(sync_one, paths))
        for folder in folders:  # the renames themselves
            sync_one(folder)
        self._pending.clear()


@functools.cache
def _umask() -> int:
    """The process's umask (read once: reading it means setting it)."""
    umask = os.umask(0)
    os.umask(umask)
    return umask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, defer: DeferredSync | None = None):
    """Yield a temporary path next to ``path``; on success it is renamed onto ``path``.

    Use for writers that want a file name (VTK, images): ``with atomic_path(p) as tmp: write(tmp)``.
    With ``defer``, the file's fsync is left to ``defer.sync()``.
    """
    with _atomic_file(path, defer, keep_open=False) as tmp:
        yield tmp


def _write_all(fd: int, data) -> None:
    """Write every byte of ``data`` to the open file ``fd`` (os.write may write part of it)."""
    view = memoryview(data).cast("B")
    while view:
        view = view[os.write(fd, view) :]


@contextlib.contextmanager
def _atomic_file(path: str | os.PathLike, defer: DeferredSync | None, keep_open: bool):
    """The temporary file of an atomic write: yields its open descriptor (``keep_open``, closed
    after the block) or its path; renames it onto ``path`` after the block, removes it if the
    block fails."""
    path = Path(path)
    if not path.parent.is_dir():
        path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        try:
            os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual permissions
            if keep_open:
                yield fd
        finally:
            os.close(fd)
        if not keep_open:
            yield Path(tmp)
        if defer is None:
            _commit(tmp, path)
        else:
            _commit(tmp, path, durable=False)
            defer.add(path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.errno is not None and exc.filename is None:
            exc.filename = str(path)  # e.g. ENOSPC from a write(): name the file it was for
        raise


def atomic_write_text(path: str | os.PathLike, text: str, defer: DeferredSync | None = None) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path, defer) as tmp:
        Path(tmp).write_text(text)


def atomic_write_bytes(path: str | os.PathLike, data: bytes, defer: DeferredSync | None = None) -> None:
    """Write ``data`` to ``path`` atomically, through the temporary file's own descriptor (opening
    it again by name made a 30 kB write 0.25 ms instead of 0.15: benchmarks/bench_output_writes.py)."""
    with _atomic_file(path, defer, keep_open=True) as fd:
        _write_all(fd, data)


def memory_hdf5(**options):
    """An empty h5py.File held in memory (HDF5's core driver, no backing file); its bytes are
    ``f.id.get_file_image()`` after ``f.flush()``. ``options`` go to h5py.File."""
    import h5py

    return h5py.File(memory_name(), "w", driver="core", backing_store=False, **options)


_memory_names = itertools.count()


def memory_name() -> str:
    """A name for a file held in memory (HDF5 needs the names of open files to differ)."""
    return f"in-memory-{os.getpid()}-{next(_memory_names)}.hdf5"


def hdf5_image(f) -> bytes:
    """The bytes of an in-memory h5py.File (see :func:`memory_hdf5`), which is closed."""
    try:
        f.flush()
        return f.id.get_file_image()
    finally:
        f.close()


@contextlib.contextmanager
def atomic_hdf5(path: str | os.PathLike, defer: DeferredSync | None = None, **options):
    """Yield an h5py.File built in memory; on success its bytes are written to ``path`` atomically.

    ``options`` go to h5py.File (e.g. track_order=True).
    """
    f = memory_hdf5(**options)
    try:
        yield f
    except BaseException:
        f.close()
        raise
    atomic_write_bytes(path, hdf5_image(f), defer)
