"""Snapshot templates: a run's first snapshot written without HDF5.

A run's snapshots after the first are made from the previous file's bytes by copying the new
values in at known offsets (:class:`warpsph.io.snapshot.SnapshotWriter`); only the first is built
by HDF5, which costs an import of h5py and about 250 attribute creations (40-50 ms, 1 ms of every
output's share in a 41-output run). Two snapshots that differ only in numeric values at those
offsets are the same bytes elsewhere: HDF5 lays a file out from its structure (names, order,
types, shapes, strings), not from the values. So a run stores the bytes of its last snapshot
with the offsets (a *template*) when its outputs are synced (before a checkpoint and the
summary), and a later run whose first snapshot has the same structure makes it from the
template as it makes every later snapshot: a file byte for byte equal to one HDF5 builds afresh
(``tests/test_snapshot_writer.py``). A run that used a template stores it again only where it
found more offsets (a value that changed for the first time).

A template is used only where everything else matches exactly, and is otherwise ignored (the
snapshot is built by HDF5 as before, never written from a template that does not fit):

* its file name is a hash of the structure (every group, dataset and attribute name in order,
  each attribute's type, dtype and shape, every string's value, the datasets' dtypes, shapes and
  options, the file options) together with the versions of the code that writes the bytes:
  this format, warpsph's version, the source of the modules that lay the file out
  (snapshot.py, atomic.py, this one), numpy's version, and the installed h5py and HDF5 (the
  size and modification time of h5py's compiled modules and bundled libraries, read without
  importing h5py); the header repeats the full hashes;
* every numeric value that the template does not patch (the unit factors, the particle counts,
  the dimension, ...) hashes to the template's (``values`` in its header);
* every patched value has the template's byte count there, and every dataset is patched;
* the file is complete: its image has the recorded length and SHA-256 hash.

Before a template is stored, HDF5 itself reads every patch point back: a copy of the bytes with
distinct bytes written at every point is opened, and each attribute and dataset must
read exactly those bytes. An offset that is not where HDF5 keeps the value, or a point whose
write would touch anything else HDF5 reads, stores nothing.

The templates live in ``$WARPSPH_TEMPLATE_DIR`` (``off`` turns them off), else
``$XDG_CACHE_HOME/warpsph/snapshot-templates`` or ``~/.cache/warpsph/snapshot-templates``;
one file per structure, ``snapshot-<hash>.tmpl``: a header line, a JSON line, then the image
compressed with zlib, its datasets' bytes zeroed (a template's size does not grow with the
particle count). A template is written atomically (a temporary file renamed into place) and
without fsync: a file lost or torn by a crash of the machine fails the checks above and is
replaced by the next run. A folder that cannot be written leaves the runs as they were.
At most MAX_TEMPLATES files are kept; the oldest go first.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import tempfile
import zlib
from pathlib import Path

import numpy as np

from .atomic import _umask

#: Bump when the way a layout becomes bytes changes in a way the keys below would not see.
FORMAT = 1
MAGIC = b"warpsph snapshot template\n"
#: Templates kept in the folder (one per snapshot structure: scene, particle count, ...).
MAX_TEMPLATES = 64


def template_dir() -> Path | None:
    """The folder of snapshot templates (see the module docstring); None: templates are off."""
    configured = os.environ.get("WARPSPH_TEMPLATE_DIR")
    if configured is not None:
        if configured.strip().lower() in ("", "off"):
            return None
        return Path(configured).expanduser()
    base = os.environ.get("XDG_CACHE_HOME")
    if not base:
        try:
            base = str(Path.home() / ".cache")
        except (RuntimeError, KeyError):  # no home folder: no templates
            return None
    return Path(base) / "warpsph" / "snapshot-templates"


@functools.cache
def code_key() -> str | None:
    """Hash of the code that turns a layout into bytes: this format, warpsph's and numpy's
    versions, the layout modules' source, the installed h5py and its HDF5 (files' sizes and
    modification times; h5py is not imported). None where h5py or the sources cannot be found."""
    import importlib.util

    from .. import __version__

    digest = hashlib.sha256(f"format {FORMAT}\nwarpsph {__version__}\nnumpy {np.__version__}\n".encode())
    here = Path(__file__).resolve().parent
    try:
        for name in ("snapshot.py", "atomic.py", "template.py"):
            digest.update(name.encode() + b"\n" + (here / name).read_bytes())
        spec = importlib.util.find_spec("h5py")
        if spec is None or not spec.submodule_search_locations:
            return None
        package = Path(list(spec.submodule_search_locations)[0])
        folders = [package, package.parent / "h5py.libs"]  # the wheel's bundled HDF5, if any
        for folder in folders:
            if not folder.is_dir():
                continue
            for entry in sorted(os.scandir(folder), key=lambda e: e.name):
                if entry.is_file() and (entry.name == "version.py" or ".so" in entry.name or entry.name.endswith((".pyd", ".dll", ".dylib"))):
                    stat = entry.stat()
                    digest.update(f"{entry.path} {stat.st_size} {stat.st_mtime_ns}\n".encode())
    except (OSError, ValueError, ImportError):
        return None
    return digest.hexdigest()


class _Unsupported(Exception):
    """An attribute of a type that templates do not describe: no template for this layout."""


def _attribute(name: str, value) -> tuple[str, bool]:
    """(token describing attribute ``name`` for the structure key, whether its value is a
    numeric one that a template may patch or must match by value)."""
    if isinstance(value, np.ndarray):
        kind = value.dtype.kind
        if kind in "iuf" and value.dtype.byteorder in "=<|":
            return repr(("array", name, value.dtype.str, value.shape)), True
        if kind in "bS":  # booleans (HDF5 enums) and byte strings: matched by value
            return repr(("array by value", name, value.dtype.str, value.shape, value.tobytes())), False
        raise _Unsupported(name)
    if isinstance(value, np.bytes_):
        return repr(("bytes", name, bytes(value))), False
    if isinstance(value, bool):
        return repr(("bool", name, value)), False
    if isinstance(value, str):
        return repr(("str", name, value)), False
    if isinstance(value, (float, int)):
        dtype = np.asarray(value).dtype
        if dtype.kind not in "iuf":  # an int beyond 64 bits
            raise _Unsupported(name)
        return repr((type(value).__name__, name, dtype.str)), True
    if isinstance(value, (np.floating, np.integer)):
        return repr(("scalar", name, value.dtype.str)), True
    raise _Unsupported(name)


def describe(layout) -> tuple[str, dict] | None:
    """(structure hash, {point key: value}) of a snapshot layout; None where it holds something
    that templates do not describe. Point keys are those of SnapshotWriter's offsets: a member
    path (a dataset's data) or (member path, attribute name)."""
    from .snapshot import DatasetLayout, Layout

    tokens: list[str] = [repr(("file", sorted(layout.options.items())))]
    points: dict = {}

    def visit(node, path):
        for name, value in node.attrs.items():
            token, numeric = _attribute(name, value)
            tokens.append(token)
            if numeric:
                points[(path, name)] = value
        if isinstance(node, DatasetLayout):
            return
        for name, member in node.members.items():
            here = path + ((name, isinstance(member, Layout)),)
            if isinstance(member, Layout):
                tokens.append(repr(("group", name, sorted(member.options.items()))))
                visit(member, here)
                tokens.append("end")
            else:
                data = member.data
                if data.dtype.kind not in "iuf" or data.dtype.byteorder not in "=<|":
                    raise _Unsupported(name)  # its bytes are not simply the array's
                tokens.append(repr(("dataset", name, data.dtype.str, data.shape, sorted(member.options.items()))))
                points[here] = data
                visit(member, here)
                tokens.append("end")

    try:
        visit(layout, ())
    except _Unsupported:
        return None
    code = code_key()
    if code is None:
        return None
    digest = hashlib.sha256(code.encode() + b"\n")
    for token in tokens:
        digest.update(token.encode("utf-8", "surrogatepass") + b"\n")
    return digest.hexdigest(), points


def _value_bytes(value) -> bytes:
    """A numeric value's bytes as the snapshot holds them (see snapshot._attribute_bytes)."""
    return np.ascontiguousarray(value).tobytes()


def _values_key(points: dict, patched: set) -> str:
    """Hash of every numeric value that a template does not patch, in layout order."""
    digest = hashlib.sha256()
    for key, value in points.items():
        if key not in patched:
            digest.update(repr(key).encode("utf-8", "surrogatepass") + b"\n" + _value_bytes(value) + b"\n")
    return digest.hexdigest()


def _is_attribute(key) -> bool:
    """A point key (member path, attribute name), not a dataset's member path."""
    return isinstance(key[-1], str)


def _point_json(key) -> list:
    path, attribute = key if _is_attribute(key) else (key, None)
    return [[[name, is_group] for name, is_group in path], attribute]


def _point_key(item):
    path = tuple((str(name), bool(is_group)) for name, is_group in item[0])
    return path if item[1] is None else (path, str(item[1]))


def _file(directory: Path, structure: str) -> Path:
    return directory / f"snapshot-{structure[:32]}.tmpl"


def first_image(directory: Path, layout, described=None) -> tuple[bytes, dict] | None:
    """(bytes of ``layout`` made from its stored template, {point key: offset}), or None where
    there is no template for it or the template does not fit (see the module docstring)."""
    described = describe(layout) if described is None else described
    if described is None:
        return None
    structure, points = described
    try:
        blob = _file(directory, structure).read_bytes()
    except OSError:
        return None
    try:
        if not blob.startswith(MAGIC):
            return None
        end = blob.index(b"\n", len(MAGIC))
        header = json.loads(blob[len(MAGIC):end])
        if header.get("format") != FORMAT or header.get("structure") != structure:
            return None
        image = zlib.decompress(blob[end + 1:])
        if len(image) != header["length"] or hashlib.sha256(image).hexdigest() != header["image_sha256"]:
            return None
        offsets = {}
        sizes = {}
        for item, offset, size in header["points"]:
            key = _point_key(item)
            offsets[key], sizes[key] = int(offset), int(size)
    except (ValueError, KeyError, TypeError, zlib.error):
        return None
    if any(key not in points for key in offsets):
        return None
    if any(not _is_attribute(key) and key not in offsets for key in points):  # a dataset not patched
        return None
    if _values_key(points, set(offsets)) != header.get("values"):
        return None
    patched = bytearray(image)
    for key, offset in offsets.items():
        data = _value_bytes(points[key])
        if len(data) != sizes[key] or offset < 0 or offset + len(data) > len(patched):
            return None
        patched[offset:offset + len(data)] = data
    return bytes(patched), offsets


def _read_back(image: bytes, points: dict, offsets: dict) -> bool:
    """Whether HDF5 reads, at every point, the bytes written at its offset: distinct bytes (a
    hash of the point's number) are written at every point of a copy of ``image`` and each
    attribute and dataset is read back through HDF5."""
    import h5py

    from .atomic import memory_name

    probe = bytearray(image)
    expected = {}
    for number, (key, offset) in enumerate(offsets.items()):
        size = len(_value_bytes(points[key]))
        block = hashlib.sha256(f"read-back point {number}".encode()).digest()  # distinct for every point
        expected[key] = (block * (size // len(block) + 1))[:size]
        probe[offset:offset + size] = expected[key]
    fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
    fapl.set_fapl_core(backing_store=False)
    fapl.set_file_image(bytes(probe))
    try:
        fid = h5py.h5f.open(memory_name().encode(), h5py.h5f.ACC_RDONLY, fapl=fapl)
    except Exception:
        return False
    try:
        root = h5py.h5g.open(fid, b"/")
        for key, want in expected.items():
            path, attribute = key if _is_attribute(key) else (key, None)
            target = root
            for name, is_group in path:
                target = (h5py.h5g.open if is_group else h5py.h5d.open)(target, name.encode())
            if attribute is None:
                out = np.empty(target.shape, dtype=target.dtype)
                target.read(h5py.h5s.ALL, h5py.h5s.ALL, out)
            else:
                attr = h5py.h5a.open(target, attribute.encode())
                out = np.empty(attr.shape, dtype=attr.dtype)
                attr.read(out)
            if out.tobytes() != want:
                return False
    except Exception:  # anything HDF5 cannot read: no template
        return False
    finally:
        fid.close()
    return True


def store(directory: Path, layout, image: bytes, offsets: dict, described=None) -> bool:
    """Store ``image`` (the bytes of ``layout``) with ``offsets`` as the template of its
    structure, after HDF5 read every point back; False where nothing was stored."""
    described = describe(layout) if described is None else described
    if described is None:
        return False
    structure, points = described
    usable = {key: offset for key, offset in offsets.items() if key in points}
    if any(not _is_attribute(key) and key not in usable for key in points):
        return False  # a dataset whose bytes are not at a known offset
    spans = sorted((offset, offset + len(_value_bytes(points[key]))) for key, offset in usable.items())
    if any(start < 0 or end > len(image) for start, end in spans) or any(a[1] > b[0] for a, b in zip(spans, spans[1:])):
        return False
    if not _read_back(image, points, usable):
        return False
    skeleton = bytearray(image)
    for key, offset in usable.items():
        if not _is_attribute(key):  # a dataset's data: written by every use
            skeleton[offset:offset + points[key].nbytes] = bytes(points[key].nbytes)
    skeleton = bytes(skeleton)
    header = {
        "format": FORMAT,
        "structure": structure,
        "values": _values_key(points, set(usable)),
        "length": len(skeleton),
        "image_sha256": hashlib.sha256(skeleton).hexdigest(),
        "points": [[_point_json(key), offset, len(_value_bytes(points[key]))] for key, offset in usable.items()],
    }
    blob = MAGIC + json.dumps(header, separators=(",", ":")).encode() + b"\n" + zlib.compress(skeleton, 1)
    try:
        directory.mkdir(parents=True, exist_ok=True)
        target = _file(directory, structure)
        fd, tmp = tempfile.mkstemp(prefix="." + target.name + ".", suffix=".tmp", dir=directory)
        try:
            os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600
            with os.fdopen(fd, "wb") as f:
                f.write(blob)
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
        _prune(directory, keep=target)
    except OSError:
        return False
    return True


def _prune(directory: Path, keep: Path) -> None:
    """Keep at most MAX_TEMPLATES templates in ``directory``: the oldest go first."""
    entries = [e for e in os.scandir(directory) if e.name.startswith("snapshot-") and e.name.endswith(".tmpl")]
    if len(entries) <= MAX_TEMPLATES:
        return
    entries.sort(key=lambda e: e.stat().st_mtime_ns)
    for entry in entries[: len(entries) - MAX_TEMPLATES]:
        if entry.path != str(keep):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
