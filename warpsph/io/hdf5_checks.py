"""Reading HDF5 files that warpsph did not necessarily write (checkpoints, snapshots, cached
planets, snapshots the renderer reads), without trusting them.

A file handed back to warpsph may be truncated, edited, or crafted. :class:`CheckedFile` opens it
read-only and checks everything before it is used:

* only a regular file is opened (a FIFO would block, a folder is not a file);
* every object read is reached through hard links or soft links inside the file: an external
  link (a path into another file), a virtual dataset (values mapped from other files) and a
  dataset with external raw storage (values in another file) are refused, never followed;
* a dataset's dtype kind, rank and shape are checked from its metadata, and so is its declared
  size: the bytes of every dataset read from one file must fit in the memory available
  (preflight.available_memory_bytes) *before* any is read. A chunked dataset declared with 2^40
  rows costs a few hundred bytes of file and would otherwise be a 56 TiB allocation;
* an attribute's type and size are checked before it is read; strings are bounded;
* values are then checked for the rules the caller states (finite, > 0, >= 0, in a set).

Every refusal is a SceneError of one line naming the file, the dataset or attribute and what is
allowed, e.g. ``checkpoint_000000012.hdf5: /State/Masses: 2 values are not > 0 (masses must be
positive)``.
"""

from __future__ import annotations

import math
import os
import stat
from pathlib import Path

import numpy as np

from ..errors import SceneError

#: Soft links followed one after another at most (a longer chain is a cycle or a crafted file).
MAX_LINK_DEPTH = 8
#: Most members of one group looked at (warpsph's groups hold fewer than 20).
MAX_GROUP_MEMBERS = 4096
#: Longest string attribute read [bytes], unless the caller allows more.
MAX_STRING_BYTES = 1 << 20
#: Numeric dtype kinds by name, for messages.
_KIND_NAMES = {"f": "floating-point", "i": "integer", "u": "unsigned integer", "b": "boolean"}


def _kinds(kinds: str) -> str:
    return " or ".join(_KIND_NAMES.get(k, k) for k in kinds)


def _shape_text(shape) -> str:
    return "(" + ", ".join("N" if d is None else str(d) for d in shape) + (",)" if len(shape) == 1 else ")")


def _describe_dtype(dtype) -> str:
    if dtype.kind == "V":
        return "a compound or opaque type"
    if dtype.kind in "OSU":
        return "strings or objects"
    return str(dtype)


class CheckedFile:
    """One HDF5 file opened read-only for checked reading (a context manager).

    ``label`` starts every message (by default the path). Datasets are first looked at with
    :meth:`dataset` (metadata only: type, shape, links, declared size); :meth:`read` reads one,
    after checking that everything declared so far fits in memory."""

    def __init__(self, path, label: str | None = None, what: str = "HDF5 file"):
        self.path = Path(path)
        self.label = label or str(self.path)
        self.what = what
        self.declared = 0  # bytes of the datasets looked at so far
        self.file = None

    # ------------------------------------------------------------------ opening

    def __enter__(self) -> CheckedFile:
        import h5py

        try:
            info = os.stat(self.path)
        except FileNotFoundError:
            raise SceneError(f"{self.label}: no such {self.what}") from None
        except OSError as exc:
            raise SceneError(
                f"{self.label}: cannot read the {self.what} ({exc.strerror or exc.__class__.__name__})"
            ) from None
        if not stat.S_ISREG(info.st_mode):
            raise SceneError(f"{self.label}: not a regular file (a {self.what} is an HDF5 file)")
        try:
            self.file = h5py.File(self.path, "r")
        except OSError:
            raise SceneError(f"{self.label}: not an HDF5 file (or truncated)") from None
        return self

    def __exit__(self, *exc) -> bool:
        if self.file is not None:
            self.file.close()
        return False

    def fail(self, where: str, what: str) -> SceneError:
        """The one-line error '<label>: <where>: <what>'."""
        return SceneError(f"{self.label}: {where}: {what}" if where else f"{self.label}: {what}")

    # ------------------------------------------------------------------ objects and links

    def _resolve(self, name: str, depth: int = 0):
        """The object at absolute path ``name``, reached only through links inside the file;
        None if there is none."""
        import h5py

        if depth > MAX_LINK_DEPTH:
            raise self.fail(name, f"soft links nested deeper than {MAX_LINK_DEPTH} (a cycle?)")
        node = self.file
        here = ""
        parts = [p for p in name.split("/") if p]
        for i, part in enumerate(parts):
            try:
                link = node.get(part, getlink=True)
            except (OSError, KeyError, ValueError, RuntimeError):
                raise self.fail(f"{here}/{part}", "cannot be read (damaged file?)") from None
            here = f"{here}/{part}"
            if link is None:
                return None
            if isinstance(link, h5py.ExternalLink):
                raise self.fail(
                    here,
                    f"an external link to {link.filename}:{link.path}; links to other files are refused, not followed",
                )
            if isinstance(link, h5py.SoftLink):
                target = link.path if link.path.startswith("/") else f"{here.rsplit('/', 1)[0]}/{link.path}"
                rest = "/".join(parts[i + 1 :])
                return self._resolve(f"{target}/{rest}" if rest else target, depth + 1)
            if not isinstance(link, h5py.HardLink):  # a user-defined link class
                raise self.fail(here, "a link of an unknown kind; only links inside the file are followed")
            try:
                node = node[part]
            except (OSError, KeyError, ValueError, RuntimeError):
                raise self.fail(here, "cannot be read (damaged file?)") from None
        return node

    def group(self, name: str, required: bool = True):
        """The group at ``name`` (absolute path); None if absent and not ``required``."""
        import h5py

        node = self._resolve(name)
        if node is None:
            if required:
                raise self.fail("", f"no group {name} (not a {self.what})")
            return None
        if not isinstance(node, h5py.Group):
            raise self.fail(name, "is not a group")
        return node

    def members(self, name: str) -> list[str]:
        """The member names of group ``name`` (at most MAX_GROUP_MEMBERS)."""
        group = self.group(name)
        try:
            count = len(group)
        except (OSError, RuntimeError):
            raise self.fail(name, "cannot be read (damaged file?)") from None
        if count > MAX_GROUP_MEMBERS:
            raise self.fail(name, f"{count} members; at most {MAX_GROUP_MEMBERS}")
        return list(group.keys())

    # ------------------------------------------------------------------ datasets

    def dataset(self, name: str, kinds: str, shape: tuple, required: bool = True):
        """The dataset at ``name`` after checking its metadata: a dtype of one of ``kinds``
        (numpy kinds, e.g. "f" or "iu"), a shape matching ``shape`` (ints, or None for any
        length; a tuple of such tuples: any of them), stored in this file. Its declared bytes are
        added to the read budget. None if it is absent and not ``required``."""
        import h5py

        node = self._resolve(name)
        if node is None:
            if required:
                raise self.fail(name, "missing")
            return None
        if not isinstance(node, h5py.Dataset):
            raise self.fail(name, "is not a dataset")
        try:
            virtual, external = node.is_virtual, node.external
            dtype, actual = node.dtype, node.shape
        except (OSError, RuntimeError, ValueError, TypeError):
            raise self.fail(name, "cannot be read (damaged file?)") from None
        if virtual:
            raise self.fail(name, "a virtual dataset (values mapped from other files); refused, not followed")
        if external:
            raise self.fail(name, "stored in external files; refused, not followed")
        if dtype.kind not in kinds:
            raise self.fail(name, f"holds {_describe_dtype(dtype)}; expected {_kinds(kinds)} values")
        allowed = shape if shape and isinstance(shape[0], tuple) else (shape,)
        if actual is None or not any(
            len(actual) == len(s) and all(w is None or w == a for w, a in zip(s, actual)) for s in allowed
        ):
            expected = " or ".join(_shape_text(s) for s in allowed)
            raise self.fail(name, f"shape {actual}; expected {expected}")
        self.declared += math.prod(actual) * dtype.itemsize
        return node

    def read(self, dataset) -> np.ndarray:
        """The values of a dataset returned by :meth:`dataset`, once the bytes declared so far
        are known to fit in the available memory."""
        from warpsph.config.preflight import available_memory_bytes

        limit = available_memory_bytes()
        if limit is not None and self.declared > limit:
            raise self.fail(
                dataset.name,
                f"declares {math.prod(dataset.shape)} values ({self.declared / 2**30:.3g} GiB with the other "
                f"datasets read), more than the {limit / 2**30:.3g} GiB of memory available; refused before reading",
            )
        try:
            return dataset[()]
        except (OSError, RuntimeError, ValueError, TypeError, MemoryError):
            raise self.fail(dataset.name, "cannot be read (truncated or damaged file?)") from None

    def array(self, name: str, kinds: str, shape: tuple, required: bool = True) -> np.ndarray | None:
        """:meth:`dataset` then :meth:`read`; None if absent and not ``required``."""
        ds = self.dataset(name, kinds, shape, required)
        return None if ds is None else self.read(ds)

    # ------------------------------------------------------------------ attributes

    def attribute(
        self,
        group: str,
        name: str,
        kinds: str,
        max_values: int = 1,
        required: bool = True,
        max_bytes: int = MAX_STRING_BYTES,
    ):
        """Attribute ``name`` of ``group``: a string (kinds contains "s"), or a number / numeric
        array of one of ``kinds`` with at most ``max_values`` values. A 1-element array (SWIFT's
        style) comes back as its element. None if absent and not ``required``."""
        import h5py

        obj = self._resolve(group)
        where = f"{group.rstrip('/')}/@{name}" if group != "/" else f"/@{name}"
        if obj is None or name not in obj.attrs:
            if required:
                raise self.fail(where, "missing")
            return None
        try:
            aid = h5py.h5a.open(obj.id, name.encode())
            space, dtype, stored = aid.shape, aid.dtype, aid.get_storage_size()
        except (OSError, RuntimeError, ValueError, TypeError, KeyError):
            raise self.fail(where, "cannot be read (damaged file?)") from None
        count = math.prod(space) if space is not None else 0
        string = h5py.check_string_dtype(dtype) is not None or dtype.kind == "S"
        if string:
            if "s" not in kinds:
                raise self.fail(where, f"a string; expected {_kinds(kinds.replace('s', ''))} values")
            if count != 1:
                raise self.fail(where, f"{count} strings; expected one")
            if stored > max_bytes:
                raise self.fail(where, f"{stored} bytes; at most {max_bytes}")
        else:
            numeric = kinds.replace("s", "")
            if not numeric:
                raise self.fail(where, f"holds {_describe_dtype(dtype)}; expected a string")
            if dtype.kind not in numeric:
                raise self.fail(where, f"holds {_describe_dtype(dtype)}; expected {_kinds(numeric)} values")
            if count < 1 or count > max_values:
                raise self.fail(where, f"{count} values; expected {'one' if max_values == 1 else f'1 to {max_values}'}")
        try:
            value = obj.attrs[name]
        except (OSError, RuntimeError, ValueError, TypeError, UnicodeDecodeError):
            raise self.fail(where, "cannot be read (damaged file, or not UTF-8 text)") from None
        if string:
            value = np.asarray(value, dtype=object).reshape(-1)[0] if not isinstance(value, (str, bytes)) else value
            if isinstance(value, bytes):
                try:
                    value = value.decode("utf-8")
                except UnicodeDecodeError:
                    raise self.fail(where, "not UTF-8 text") from None
            if len(value) > max_bytes:
                raise self.fail(where, f"{len(value)} characters; at most {max_bytes}")
            return str(value)
        arr = np.asarray(value)
        return arr.reshape(-1)[0].item() if max_values == 1 else arr.reshape(-1)


# ---------------------------------------------------------------------- value rules


def check_values(checked: CheckedFile, name: str, values: np.ndarray, rule: str | None = None, what: str = "") -> None:
    """Refuse non-finite floating-point values and, per ``rule``, values not > 0 ("positive"),
    not >= 0 ("nonnegative"); ``what`` explains the rule in the message."""
    values = np.asarray(values)
    if values.dtype.kind == "f":
        finite = np.isfinite(values)
        bad = int(np.count_nonzero(~finite))
        if bad:
            row = int(np.argwhere((~finite).reshape(len(values), -1).any(axis=1))[0, 0]) if values.ndim else 0
            held = "a non-finite value" if bad == 1 else f"{bad} non-finite values, the first"
            raise checked.fail("", f"{name} holds {held} (row {row}); all values must be finite numbers")
    if rule == "positive":
        bad = int(np.count_nonzero(~(values > 0)))
        if bad:
            raise checked.fail(
                name, f"{bad} value{'s are' if bad > 1 else ' is'} not > 0{f' ({what})' if what else ''}"
            )
    elif rule == "nonnegative":
        bad = int(np.count_nonzero(~(values >= 0)))
        if bad:
            raise checked.fail(
                name, f"{bad} value{'s are' if bad > 1 else ' is'} negative{f' ({what})' if what else ''}"
            )


def check_number(checked: CheckedFile, where: str, value, low=None, low_open: bool = False, what: str = "") -> None:
    """Refuse a non-finite number, or one below ``low`` (at or below it with ``low_open``)."""
    if isinstance(value, float) and not math.isfinite(value):
        raise checked.fail(where, f"{value!r} is not finite{f' ({what})' if what else ''}")
    if low is not None and (value <= low if low_open else value < low):
        raise checked.fail(where, f"{value!r} must be {'>' if low_open else '>='} {low}{f' ({what})' if what else ''}")
