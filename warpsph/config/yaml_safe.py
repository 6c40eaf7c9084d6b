"""Reading YAML that a user hands in (scenes, studies, --set values), with hostile input in mind.

PyYAML's safe loader builds only plain data, but it still

* expands aliases: a few hundred bytes of nested ``&a [*a, *a, ...]`` ("billion laughs") grow
  into gigabytes once a message prints the value; scene files never need anchors, so any anchor
  or alias is refused;
* resolves a duplicated key to its last value without a word (two ``gas:`` sections): refused;
* raises ValueError for an integer of more digits than Python's int-string limit (4300) and
  RecursionError for deeply nested brackets: both become one-line SceneErrors.

Files are read only when they are regular files of at most ``MAX_FILE_BYTES`` (a FIFO would block
forever, /dev/zero never ends). :func:`short` truncates any value shown in a message.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

import yaml

from warpsph.errors import SceneError

#: Largest scene or study file read [bytes]; the shipped ones are below 4 KiB.
MAX_FILE_BYTES = 1 << 20
#: Longest integer literal accepted [digits]; 1e30 particles already fails every bound.
MAX_INT_DIGITS = 30
#: Deepest nesting of sections and lists accepted.
MAX_DEPTH = 32
#: Values shown in messages are cut to this many characters.
MESSAGE_VALUE_CHARS = 60


def cut(text: str, limit: int = MESSAGE_VALUE_CHARS) -> str:
    """``text`` cut to ``limit`` characters (ending in '...')."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def short(value, limit: int = MESSAGE_VALUE_CHARS) -> str:
    """``repr(value)`` cut to ``limit`` characters, for one-line messages."""
    return cut(repr(value), limit)


class _Loader(yaml.SafeLoader):
    """SafeLoader that refuses anchors, aliases, duplicate keys, long integers and deep nesting."""

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
            raise yaml.constructor.ConstructorError(
                None, None, "anchors and aliases (&name, *name) are not allowed", event.start_mark
            )
        depth = getattr(self, "_depth", 0)
        if depth >= MAX_DEPTH:
            raise yaml.constructor.ConstructorError(
                None, None, f"nested deeper than {MAX_DEPTH} levels", event.start_mark
            )
        self._depth = depth + 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth = depth

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                duplicate = key in seen
            except TypeError:  # an unhashable key (a list): PyYAML reports it below
                break
            if duplicate:
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {short(key)}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node):
        digits = sum(ch in "0123456789abcdefABCDEF" for ch in str(node.value).removeprefix("0x"))  # hex too
        if digits > MAX_INT_DIGITS:
            raise yaml.constructor.ConstructorError(
                None, None, f"an integer of {digits} digits (at most {MAX_INT_DIGITS})", node.start_mark
            )
        return super().construct_yaml_int(node)


_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_yaml_int)


def loads(text: str, where: str):
    """Parse YAML ``text``; any problem is a SceneError '<where>: malformed YAML at line L, column C: ...'."""
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "malformed YAML"
        raise SceneError(f"{where}: malformed YAML{at}: {cut(problem, 80)}") from None
    except RecursionError:
        raise SceneError(f"{where}: malformed YAML: nested too deeply") from None
    except ValueError as exc:  # e.g. a date that does not exist (2020-13-45)
        raise SceneError(f"{where}: malformed YAML: {cut(str(exc), 80)}") from None


def read_text(path, what: str = "scene file") -> str:
    """The text of a regular file of at most MAX_FILE_BYTES; else a one-line SceneError."""
    path = Path(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise SceneError(f"{path}: no such {what}") from None
    except OSError as exc:
        raise SceneError(f"{path}: cannot read the {what} ({exc.strerror or exc.__class__.__name__})") from None
    if not stat.S_ISREG(info.st_mode):
        raise SceneError(f"{path}: not a regular file (a {what} is a YAML text file)")
    if info.st_size > MAX_FILE_BYTES:
        raise SceneError(f"{path}: {info.st_size} bytes; a {what} is at most {MAX_FILE_BYTES} bytes")
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise SceneError(f"{path}: cannot read the {what} ({exc.strerror or exc.__class__.__name__})") from None
    if len(data) > MAX_FILE_BYTES:
        raise SceneError(f"{path}: more than {MAX_FILE_BYTES} bytes; a {what} is at most {MAX_FILE_BYTES} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise SceneError(f"{path}: not UTF-8 text (a {what} is a YAML text file)") from None


def load_file(path, what: str = "scene file"):
    """Read and parse a YAML file with :func:`read_text` and :func:`loads`."""
    return loads(read_text(path, what), str(path))


class _Dumper(yaml.SafeDumper):
    """SafeDumper that never writes anchors (files it writes are read back by :func:`loads`)."""

    def ignore_aliases(self, data):
        return True


def dumps(data, **options) -> str:
    """YAML text of plain ``data`` without anchors or aliases (options as for yaml.safe_dump)."""
    return yaml.dump(data, Dumper=_Dumper, **options)
