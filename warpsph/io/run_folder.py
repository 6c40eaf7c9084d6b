"""Run and study folders: the marker that makes a folder warpsph's, the names warpsph writes in
it, and the only removals warpsph ever makes.

    OUT/.warpsph-run    {"format": "warpsph-folder-1", "kind": "run" | "study", "warpsph": VERSION}

The marker is written atomically when warpsph takes a folder, before any output. Rules:

* ``--overwrite`` removes, in a marked folder of its kind, only regular files whose names warpsph
  writes there (:data:`RUN_LAYOUT`, :data:`STUDY_LAYOUT`) and warpsph's temporaries of those
  names (``.NAME.XXXXXXXX.tmp``); any other file, every link and every other folder stays. A
  warpsph subfolder that this empties is removed, a non-empty one stays.
* A folder without the marker is never walked, listed below its top level, or emptied: a
  non-empty one is refused, with or without ``--overwrite`` (exit 2).
* warpsph writes nothing through a symbolic link: the folder itself, a warpsph subfolder, or a
  file of a warpsph name that is a link is refused (exit 2, naming the link). Removals open each
  folder without following links (O_NOFOLLOW) and remove through that folder's descriptor.

Names, not a manifest of the files written: a manifest rewritten at every output would cost an
atomic write per output (1-3 ms, as much as the output itself, see io/outputs.py), and the names
are exact (``snapshot_00007.hdf5``, never ``snapshot_7.hdf5`` or ``notes.hdf5``), so a marked
folder's names say what warpsph wrote as well as a list would.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import OutputError, SceneError
from ..version import __version__
from .atomic import atomic_write_text

MARKER = ".warpsph-run"
FORMAT = "warpsph-folder-1"
LOCK_NAME = ".lock"  # io/lock.py; opened, never removed
MARKER_MAX_BYTES = 4096
#: mkstemp's random part (tempfile's alphabet, 8 characters): io/atomic.py's temporaries
_RANDOM = r"[a-z0-9_]{8}"
#: render/map_movie.py MOMENT_LABELS: stills named after a collision's moments
_MOMENTS = "contact|max_separation|end"
#: numbers as warpsph formats them: f"{n:05d}" (5 digits, more only without a leading zero)
_N5, _N9, _N3 = r"(?:\d{5}|[1-9]\d{5,})", r"(?:\d{9}|[1-9]\d{9,})", r"(?:\d{3}|[1-9]\d{3,})"
_FOLDER_FLAGS = os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW


@dataclass(frozen=True)
class Layout:
    """The names warpsph writes in a folder of one kind: top-level files and, per subfolder,
    the files in it (regular expressions of whole names)."""

    kind: str
    files: tuple[str, ...]
    folders: dict = field(default_factory=dict)
    temporaries: tuple[str, ...] = ()  # further temporary names at the top (the movie's partial file)

    def names(self, folder: str | None = None) -> re.Pattern:
        """warpsph's file names in ``folder`` (None: the top level) and their temporaries."""
        if folder is None:
            return _names(self.files, self.temporaries)
        return _names((self.folders[folder],), ())

    def temporary_names(self, folder: str | None = None) -> re.Pattern:
        """Only the temporaries of warpsph's names in ``folder``."""
        own = self.files if folder is None else (self.folders[folder],)
        return _names((), self.temporaries if folder is None else (), own)


@functools.cache
def _names(files: tuple, temporaries: tuple, temporaries_of: tuple | None = None) -> re.Pattern:
    """One pattern: ``files``, the temporaries ``.NAME.XXXXXXXX.tmp`` of ``files`` (or of
    ``temporaries_of``), and the further ``temporaries``."""
    of = files if temporaries_of is None else temporaries_of
    alternatives = [*files, *(rf"\.(?:{name})\.{_RANDOM}\.tmp" for name in of), *temporaries]
    return re.compile("(?:" + "|".join(alternatives) + ")") if alternatives else re.compile(r"(?!)")


RUN_LAYOUT = Layout(
    "run",
    files=(
        r"frames\.pvd",
        r"summary\.json",
        r"diagnostics\.csv",
        r"diagnostics\.png",
        r"scene\.yaml",
        r"movie\.(?:mp4|gif)",
        r"profiles\.png",
    ),  # the last two: render's
    folders={
        "frames": rf"frame_{_N5}\.vtp",
        "snapshots": rf"snapshot_{_N5}\.hdf5",
        "checkpoints": rf"checkpoint_{_N9}\.hdf5",
        "stills": rf"still_{_N5}(?:_(?:{_MOMENTS}))?\.png",  # render's
        "maps": rf"map_{_N5}\.hdf5",  # render's
    },
    temporaries=(r"\.movie\.partial\.(?:mp4|gif)",),  # render/movie.py MovieWriter
)
#: render's outputs in a run folder: what a resumed run removes, since they show the run before
#: it (the run's render step, scene section ``render``, draws them again from all the frames)
RENDER_OUTPUTS = Layout(
    "run",
    files=(r"movie\.(?:mp4|gif)", r"profiles\.png"),
    folders={"stills": RUN_LAYOUT.folders["stills"], "maps": RUN_LAYOUT.folders["maps"]},
    temporaries=RUN_LAYOUT.temporaries,
)
STUDY_LAYOUT = Layout("study", files=(r"points\.csv", r"table\.md", r"pareto\.png", r"study\.yaml"))
#: a study's point folders, points/NNN: run folders, with the study's own two files added
POINTS = "points"
POINT_FOLDER = re.compile(_N3)
POINT_FILES = (r"stderr\.txt", r"point\.json")
LAYOUTS = {"run": RUN_LAYOUT, "study": STUDY_LAYOUT}


# --------------------------------------------------------------------------- the marker


def read_marker(folder) -> str | None:
    """The kind of folder its marker declares ('run' or 'study'); None where there is none. A
    marker that is a link, too large, or not warpsph's JSON is refused (SceneError)."""
    path = Path(folder) / MARKER
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise SceneError(f"{path}: not a warpsph folder marker ({exc.strerror or exc}; a link or unreadable)") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise SceneError(f"{path}: not a warpsph folder marker (not a regular file)")
        data = os.read(fd, MARKER_MAX_BYTES + 1)
    finally:
        os.close(fd)
    try:
        doc = json.loads(data) if len(data) <= MARKER_MAX_BYTES else None
    except ValueError:
        doc = None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("kind") not in LAYOUTS:
        raise SceneError(f"{path}: not a warpsph folder marker (expected JSON with format {FORMAT}, kind run or study)")
    return doc["kind"]


def write_marker(folder, kind: str) -> None:
    """Mark ``folder`` as warpsph's folder of ``kind`` (atomically)."""
    text = json.dumps({"format": FORMAT, "kind": kind, "warpsph": __version__}, indent=1)
    atomic_write_text(Path(folder) / MARKER, text + "\n")


# --------------------------------------------------------------------------- checks


def _lstat(path: Path):
    try:
        return os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):  # absent (creating it reports what is in the way)
        return None
    except OSError as exc:
        raise OutputError(f"cannot examine {path}: {exc.strerror or exc}") from None


def _listdir(path: Path) -> list[str]:
    try:
        return sorted(os.listdir(path))
    except OSError as exc:
        raise OutputError(f"cannot read the folder {path}: {exc.strerror or exc}") from None


def _link_refusal(path: Path) -> SceneError:
    try:
        target = f" (to {os.readlink(path)})"
    except OSError:
        target = ""
    return SceneError(
        f"{path}: is a symbolic link{target}; warpsph writes and removes nothing through a link "
        "(remove the link, or choose another folder)"
    )


def check_folder_itself(folder: Path, what: str) -> bool:
    """Refuse a ``folder`` that is a link or not a folder; True when it exists."""
    st = _lstat(folder)
    if st is None:
        return False
    if stat.S_ISLNK(st.st_mode):
        raise SceneError(
            f"{folder}: the {what} is a symbolic link (to {os.readlink(folder)}); give the folder "
            f"itself: {folder.resolve()}"
        )
    if not stat.S_ISDIR(st.st_mode):
        raise SceneError(f"{folder}: exists and is not a folder")
    return True


def check_no_links(folder: Path, layout: Layout) -> None:
    """Refuse (SceneError naming it) a link, or a non-folder where a folder belongs, among the
    names warpsph writes in ``folder`` and in its subfolders (the top level and one level down)."""
    top = layout.names()
    for name in _listdir(folder):
        path = folder / name
        if name in layout.folders:
            st = _lstat(path)
            if st is None:
                continue
            if stat.S_ISLNK(st.st_mode):
                raise _link_refusal(path)
            if not stat.S_ISDIR(st.st_mode):
                raise SceneError(f"{path}: is not a folder (warpsph writes its {name} there); move it away")
            inner = layout.names(name)
            for sub in _listdir(path):
                if inner.fullmatch(sub) and _is_link(path / sub):
                    raise _link_refusal(path / sub)
        elif (name in (LOCK_NAME, MARKER) or top.fullmatch(name)) and _is_link(path):
            raise _link_refusal(path)


def _is_link(path: Path) -> bool:
    st = _lstat(path)
    return st is not None and stat.S_ISLNK(st.st_mode)


def check_new_folder(folder, layout: Layout, overwrite: bool, what: str) -> None:
    """Refuse, before anything is written, an output ``folder`` that a new run (or study) may not
    take: a link or a file; a non-empty one without ``overwrite``; with ``overwrite``, one that is
    not marked as warpsph's of this kind, or that holds a link where warpsph writes. A folder
    holding only the marker and the lock counts as empty (a run stopped before its first output)."""
    folder = Path(folder)
    if not check_folder_itself(folder, what):
        return
    names = _listdir(folder)
    kind = read_marker(folder) if MARKER in names else None
    if kind is not None and kind != layout.kind:
        raise SceneError(f"{folder}: is a warpsph {kind} folder, not a {layout.kind} folder; choose another --out")
    if not set(names) - {MARKER, LOCK_NAME}:
        check_no_links(folder, layout)  # the lock file
        return
    if kind is None:
        again = "" if overwrite else " (--overwrite would not apply either)"
        raise SceneError(
            f"{folder}: {what} exists and is not empty, and is not a warpsph {layout.kind} folder "
            f"(it has no {MARKER}; folders from before warpsph marked them have none){again}; "
            "choose another --out, or empty or delete the folder yourself"
        )
    if not overwrite:
        raise SceneError(f"{folder}: {what} exists and is not empty (choose another --out or pass --overwrite)")
    check_no_links(folder, layout)
    if layout is STUDY_LAYOUT:
        for point in _point_folders(folder):
            if read_marker(point) == "run":
                check_no_links(point, RUN_LAYOUT)


def _point_folders(study_folder: Path) -> list[Path]:
    """The point folders points/NNN of a study folder (real folders only; a link is refused)."""
    points = study_folder / POINTS
    st = _lstat(points)
    if st is None:
        return []
    if stat.S_ISLNK(st.st_mode):
        raise _link_refusal(points)
    if not stat.S_ISDIR(st.st_mode):
        raise SceneError(f"{points}: is not a folder (a study writes its points there); move it away")
    out = []
    for name in _listdir(points):
        if POINT_FOLDER.fullmatch(name):
            st = _lstat(points / name)
            if st is not None and stat.S_ISLNK(st.st_mode):
                raise _link_refusal(points / name)
            if st is not None and stat.S_ISDIR(st.st_mode):
                out.append(points / name)
    return out


# --------------------------------------------------------------------------- removal


@contextlib.contextmanager
def _opened(name, dir_fd=None):
    """A folder's descriptor, never through a link; None when it is absent, a link or no folder."""
    try:
        fd = os.open(name, _FOLDER_FLAGS, dir_fd=dir_fd)
    except (FileNotFoundError, NotADirectoryError):
        yield None
        return
    except OSError as exc:
        import errno

        if exc.errno == errno.ELOOP:  # a link: never followed (refused by the checks above)
            yield None
            return
        raise
    try:
        yield fd
    finally:
        os.close(fd)


def _remove_files(fd: int, where: Path, pattern: re.Pattern) -> list[Path]:
    """Remove the regular files of folder ``fd`` whose whole names match ``pattern``."""
    removed = []
    with os.scandir(fd) as entries:
        names = sorted(e.name for e in entries if pattern.fullmatch(e.name) and e.is_file(follow_symlinks=False))
    for name in names:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(name, dir_fd=fd)
            removed.append(where / name)
    return removed


def _remove_if_empty(name: str, dir_fd: int) -> None:
    with contextlib.suppress(OSError):  # not empty (a file warpsph did not write), gone, or a link
        os.rmdir(name, dir_fd=dir_fd)


def _clear(fd: int, where: Path, layout: Layout, temporaries_only: bool, extra_files: tuple = ()) -> list[Path]:
    """Remove warpsph's files (or only its temporaries) from the folder ``fd`` and its subfolders."""
    top = layout.temporary_names() if temporaries_only else _names(layout.files + extra_files, layout.temporaries)
    removed = _remove_files(fd, where, top)
    for sub in layout.folders:
        with _opened(sub, dir_fd=fd) as sfd:
            if sfd is None:
                continue
            pattern = layout.temporary_names(sub) if temporaries_only else layout.names(sub)
            removed += _remove_files(sfd, where / sub, pattern)
        if not temporaries_only:
            _remove_if_empty(sub, fd)
    return removed


def remove_outputs(folder, layout: Layout, temporaries_only: bool = False) -> list[Path]:
    """Remove warpsph's own files (the names of ``layout``; with ``temporaries_only`` only its
    temporaries) from a folder marked as ``layout.kind``; returns what was removed. An unmarked
    folder is left untouched. The marker and the lock stay (the caller is taking the folder)."""
    folder = Path(folder)
    if read_marker(folder) != layout.kind:
        return []
    with _opened(folder) as fd:
        if fd is None:
            return []
        removed = _clear(fd, folder, layout, temporaries_only)
        if layout is STUDY_LAYOUT and not temporaries_only:
            removed += _clear_points(fd, folder)
    return removed


def _clear_points(study_fd: int, study: Path) -> list[Path]:
    """A study's points/NNN: the study's two files, and in a point folder marked as a run, the
    run's files too; a point folder left with only its marker and lock is removed."""
    removed = []
    with _opened(POINTS, dir_fd=study_fd) as pfd:
        if pfd is None:
            return removed
        with os.scandir(pfd) as entries:
            names = sorted(
                e.name for e in entries if POINT_FOLDER.fullmatch(e.name) and e.is_dir(follow_symlinks=False)
            )
        for name in names:
            where = study / POINTS / name
            with _opened(name, dir_fd=pfd) as fd:
                if fd is None:
                    continue
                if read_marker(where) == "run":
                    removed += _clear(fd, where, RUN_LAYOUT, False, POINT_FILES)
                else:
                    removed += _remove_files(fd, where, _names(POINT_FILES, ()))
                left = set(os.listdir(fd))
                if left and left <= {MARKER, LOCK_NAME}:
                    removed += _remove_files(fd, where, re.compile(re.escape(LOCK_NAME) + "|" + re.escape(MARKER)))
            _remove_if_empty(name, pfd)
    _remove_if_empty(POINTS, study_fd)
    return removed


def numbered_files(folder) -> list[tuple[int, Path]]:
    """warpsph's numbered files in a run's subfolder (frames, snapshots, checkpoints, stills,
    maps; chosen by the folder's name): (number, path) of the regular files of exact warpsph
    names, by number. A link, or a folder that is one, gives nothing."""
    folder = Path(folder)
    pattern = RUN_LAYOUT.names(folder.name)
    out = []
    with _opened(folder) as fd:
        if fd is None:
            return out
        with os.scandir(fd) as entries:
            for e in entries:
                if not e.name.startswith(".") and pattern.fullmatch(e.name) and e.is_file(follow_symlinks=False):
                    out.append((int(re.search(r"\d+", e.name).group()), folder / e.name))
    return sorted(out)


def remove_file(path) -> bool:
    """Remove ``path`` if it is a regular file (never a link, a folder, or through a linked
    folder); True when it was removed."""
    path = Path(path)
    with _opened(path.parent) as fd:
        if fd is None:
            return False
        try:
            st = os.stat(path.name, dir_fd=fd, follow_symlinks=False)
        except FileNotFoundError:
            return False
        if not stat.S_ISREG(st.st_mode):
            return False
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path.name, dir_fd=fd)
            return True
    return False


def check_resume_folder(folder) -> None:
    """Refuse to continue a run in ``folder`` when it is a link, is marked as another kind, or
    holds a link where warpsph reads or writes (a folder without the marker, written before
    warpsph marked its folders, is resumed and marked)."""
    folder = Path(folder)
    check_folder_itself(folder, "run folder")
    kind = read_marker(folder)
    if kind is not None and kind != "run":
        raise SceneError(f"{folder}: is a warpsph {kind} folder, not a run folder")
    check_no_links(folder, RUN_LAYOUT)


def remove_stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Delete the temporary files an interrupted run left in its run folder ``folder``: only
    warpsph's own temporary names (``.NAME.XXXXXXXX.tmp`` of a name warpsph writes there), regular
    files, at the top and in warpsph's subfolders, in a folder marked as a run; returns what was
    removed."""
    return remove_outputs(folder, RUN_LAYOUT, temporaries_only=True)
