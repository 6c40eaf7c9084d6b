"""Warp's kernel cache (compiled kernels, WARP_CACHE_PATH or ~/.cache/warp): a cache, so a bad one
costs time, not the run.

* A cache folder that cannot be used (WARP_CACHE_PATH a regular file, under a file, not
  writable, a read-only file system): one notice, and the kernels of this process (and of the
  processes it starts: the renderer, a study's points) are compiled into a fresh temporary
  folder, removed when the command ends.
* A damaged module in the cache (a truncated object file ``.o``, a truncated or missing
  ``.meta``: a full disk or a crash while Warp wrote it), which Warp reports as "Failed to load
  CPU module" or a JSON error: one notice naming the module's folder to delete, and the module
  is compiled again into the fresh folder (Warp then uses that folder for the modules still to
  load). warpsph deletes nothing in Warp's cache: it did not write it.

Both need only public settings (WARP_CACHE_PATH, ``warp.config.kernel_cache_dir``) and one
wrapper around Warp's module loader (skipped where a Warp version has none).
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile

#: the temporary kernel folder made by this process (removed by :func:`cleanup`), or None
_fresh: str | None = None


def _notice(text: str) -> None:
    print(f"warpsph: notice: {text}", file=sys.stderr)


def _fresh_folder() -> str:
    global _fresh
    if _fresh is None:
        _fresh = tempfile.mkdtemp(prefix="warpsph-kernels-")
    return _fresh


def _cache_base() -> str:
    """The folder Warp will keep its versioned cache under (before warp.init)."""
    if "WARP_CACHE_PATH" in os.environ:
        return os.path.realpath(os.environ["WARP_CACHE_PATH"])
    home = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(home, "warp")


def _unusable(folder: str) -> str | None:
    """Why Warp could not keep its cache in ``folder`` (None: it can)."""
    try:
        os.makedirs(folder, exist_ok=True)
    except FileExistsError:
        return f"{folder} is a file, not a folder"
    except OSError as exc:
        return f"{exc.filename or folder}: {exc.strerror}"
    if not os.access(folder, os.W_OK | os.X_OK):
        return f"{folder} is not writable"
    return None


def prepare() -> None:
    """Before Warp initialises: send its cache to a fresh folder if the configured one cannot be
    used, and recompile damaged modules (see the module docstring). Called by the command lines."""
    import warp

    base = _cache_base()
    why = _unusable(os.path.join(base, warp.config.version))
    if why is not None:
        fresh = _fresh_folder()
        _notice(f"Warp's kernel cache cannot be used ({why}); compiling the kernels into {fresh} for this run")
        os.environ["WARP_CACHE_PATH"] = fresh
    _guard_module_loads()


def _guard_module_loads() -> None:
    import warp

    module_class = getattr(getattr(getattr(warp, "_src", None), "context", None), "Module", None)
    real = getattr(module_class, "load", None)
    if real is None or getattr(real, "_warpsph_guard", False):
        return

    def load(self, device, *args, **kwargs):
        if kwargs.get("binary_path") is not None or len(args) > 1:  # a binary named by the caller
            return real(self, device, *args, **kwargs)
        folder = _module_folder(self, args[0] if args else kwargs.get("block_dim"))
        truncated = _truncated_object(folder)
        if truncated is not None:  # found before Warp's linker prints its own complaint
            _recompile(folder, f"{os.path.basename(truncated)} is truncated")
        try:
            return real(self, device, *args, **kwargs)
        except Exception as exc:  # Warp raises a bare Exception for a failed CPU load; others re-raised
            if not _is_damage(exc) or _fresh is not None and warp.config.kernel_cache_dir.startswith(_fresh):
                raise
            _recompile(folder, str(exc).splitlines()[0][:120])
            return real(self, device, *args, **kwargs)

    load._warpsph_guard = True
    module_class.load = load


def _recompile(damaged: str, why: str) -> None:
    """Point Warp at the fresh folder for the modules still to load, with one notice."""
    import warp

    cache = warp.config.kernel_cache_dir
    fresh = os.path.join(_fresh_folder(), warp.config.version)
    os.makedirs(fresh, exist_ok=True)
    _notice(
        f"Warp's kernel cache holds a damaged module ({damaged}: {why}); compiling the kernels into "
        f"{fresh} for this run; delete {damaged} (or all of {cache}) to repair the cache"
    )
    warp.config.kernel_cache_dir = fresh


def _truncated_object(folder: str) -> str | None:
    """The first ELF object file (``.o``) in ``folder`` that ends before its section header
    table does (a write cut short), None if there is none."""
    try:
        names = sorted(n for n in os.listdir(folder) if n.endswith(".o"))
    except OSError:
        return None
    for name in names:
        path = os.path.join(folder, name)
        try:
            with open(path, "rb") as f:
                head = f.read(64)
                size = os.fstat(f.fileno()).st_size
        except OSError:
            return path
        if len(head) < 64 or head[:4] != b"\x7fELF" or head[4] != 2:  # not a whole 64-bit ELF header
            return path
        order = "little" if head[5] == 1 else "big"
        shoff = int.from_bytes(head[0x28:0x30], order)
        shentsize, shnum = int.from_bytes(head[0x3A:0x3C], order), int.from_bytes(head[0x3C:0x3E], order)
        if shoff + shentsize * shnum > size:
            return path
    return None


def _module_folder(module, block_dim) -> str:
    """The cache folder Warp loads ``module`` from (as Module.load names it)."""
    import warp

    try:
        name = module.get_module_identifier(block_dim if block_dim is not None else module.options["block_dim"])
    except (AttributeError, KeyError, TypeError):
        return warp.config.kernel_cache_dir
    return os.path.join(warp.config.kernel_cache_dir, name)


def _is_damage(exc: BaseException) -> bool:
    """A failure that a damaged cached module explains: the object file does not load, its
    metadata is not JSON or is missing."""
    import json

    text = str(exc)
    if isinstance(exc, json.JSONDecodeError):
        return True
    if isinstance(exc, FileNotFoundError):
        return "metadata" in text
    return type(exc) is Exception and text.startswith("Failed to load")


def cleanup() -> None:
    """Remove the temporary kernel folder this process made (none: nothing to do)."""
    global _fresh
    if _fresh is not None:
        shutil.rmtree(_fresh, ignore_errors=True)
        _fresh = None
