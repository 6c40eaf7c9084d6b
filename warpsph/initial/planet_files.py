"""Reader and writer for the SPH lab's planet files (shared/data/lab-planets/README.md).

Format: plain text, no header, one particle per line, whitespace-separated, SI units:

    x  y  z  vx  vy  vz  m  rho  p        [m, m, m, m/s, m/s, m/s, kg, kg/m³, Pa]

Blank lines are ignored. A file is read only if it is a regular file of at most MAX_FILE_BYTES.
Every value must be a finite number, and m, rho and p must be > 0.
Anything else raises :class:`warpsph.errors.SceneError` with one line that names the file, the
1-based line number and what is allowed. The lab's files use ``%.6e`` for every value (7
significant digits), and :func:`write_lab_planet` does the same.

The files give the continuum density and pressure of each particle; for an ideal gas the
specific internal energy follows as e = p / ((γ − 1) ρ) (γ = 1.4 for the lab's planets).
Only numpy is used.
"""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from warpsph.errors import SceneError
from warpsph.io.atomic import atomic_write_text

__all__ = ["ParticleTable", "read_lab_planet", "write_lab_planet", "COLUMNS"]

#: Column names, in file order, with their SI units.
COLUMNS = ("x", "y", "z", "vx", "vy", "vz", "m", "rho", "p")
_UNITS = ("m", "m", "m", "m/s", "m/s", "m/s", "kg", "kg/m^3", "Pa")
_POSITIVE = {6: "mass", 7: "density", 8: "pressure"}
_FORMAT_HINT = "x y z vx vy vz m rho p, SI units"
#: Bytes of one row in the lab's format: 9 values of "%.6e" (12 or 13 characters) and their
#: separators; the lab's Planet2400.dat is 284 505 bytes, 118.5 per particle.
BYTES_PER_ROW = 118
#: Largest planet file read [bytes], checked before reading (a huge or sparse file otherwise
#: ends in a MemoryError): 256 MiB is about 2.3 million particles, 900x the lab's largest file
#: (2400 particles, 278 KiB) and more than a run on one workstation relaxes in a day. Parsing
#: holds several times the file's size in memory (a list of Python floats per row).
MAX_FILE_BYTES = 256 << 20


@dataclass
class ParticleTable:
    """Particles of one body, SI units.

    positions  (N, 3) float64 [m]
    velocities (N, 3) float64 [m/s]
    masses     (N,)   float64 [kg], > 0
    densities  (N,)   float64 [kg/m³], > 0
    pressures  (N,)   float64 [Pa], > 0
    source     where the table came from (a file path, or a description)
    """

    positions: np.ndarray
    velocities: np.ndarray
    masses: np.ndarray
    densities: np.ndarray
    pressures: np.ndarray
    source: str = ""

    def __len__(self) -> int:
        return int(np.shape(self.masses)[0])

    @property
    def total_mass(self) -> float:
        """Σ m [kg]."""
        return float(np.sum(self.masses))

    def internal_energy(self, gamma: float) -> np.ndarray:
        """Specific internal energy e = p / ((γ − 1) ρ) [J/kg] of an ideal gas with index γ > 1."""
        if not gamma > 1.0:
            raise ValueError(f"adiabatic index gamma = {gamma!r} must be > 1")
        return np.asarray(self.pressures) / ((gamma - 1.0) * np.asarray(self.densities))


def _fail(path, lineno: int | None, what: str) -> SceneError:
    where = f"{path}: line {lineno}: " if lineno is not None else f"{path}: "
    return SceneError(where + what)


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _check_values(path, rows: list[list[float]], linenos: list[int]) -> None:
    """Raise for the first row (in file order) with a non-finite value or m, rho, p not > 0."""
    if not rows:
        return
    data = np.asarray(rows, dtype=np.float64)
    finite = np.isfinite(data)
    positive = np.ones_like(finite)
    for col in _POSITIVE:
        positive[:, col] = data[:, col] > 0.0
    ok = finite & positive
    bad_rows = ~np.all(ok, axis=1)
    if not bad_rows.any():
        return
    i = int(np.argmax(bad_rows))
    col = int(np.argmax(~ok[i]))
    value = data[i, col]
    if not finite[i, col]:
        what = f"column {col + 1} ({COLUMNS[col]}): {float(value)!r} is not finite; all values must be finite numbers"
    else:
        what = f"column {col + 1} ({COLUMNS[col]}): {_POSITIVE[col]} {value:.6g} {_UNITS[col]} must be > 0"
    raise _fail(path, linenos[i], what)


def read_lab_planet(path: str | os.PathLike) -> ParticleTable:
    """Read a lab planet file (format in the module docstring) into a :class:`ParticleTable`.

    Raises :class:`SceneError` (one line: file, 1-based line number, what is wrong and what is
    allowed) for a missing or unreadable file, an empty file, a row without exactly 9 columns, a
    value that is not a number, a non-finite value (nan, inf) and a mass, density or pressure that
    is not > 0.
    """
    p = Path(path)
    try:
        info = os.stat(p)
    except FileNotFoundError:
        raise _fail(p, None, "no such planet file") from None
    except OSError as exc:
        raise _fail(p, None, f"cannot be read ({exc.strerror or exc})") from None
    if not stat.S_ISREG(info.st_mode):
        raise _fail(p, None, "not a regular file (expected a planet file: " + _FORMAT_HINT + ")")
    if info.st_size > MAX_FILE_BYTES:
        raise _fail(
            p,
            None,
            f"{info.st_size} bytes; a planet file is at most {MAX_FILE_BYTES} bytes "
            f"(about {MAX_FILE_BYTES // BYTES_PER_ROW} particles)",
        )
    try:
        with open(p, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)  # the file may grow after the stat
    except OSError as exc:
        raise _fail(p, None, f"cannot be read ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:
        raise _fail(p, None, f"more than {MAX_FILE_BYTES} bytes; a planet file is at most {MAX_FILE_BYTES} bytes")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise _fail(p, None, "not a text file (expected whitespace-separated numbers: " + _FORMAT_HINT + ")") from None

    rows: list[list[float]] = []
    linenos: list[int] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        tokens = line.split()
        if not tokens:
            continue
        problem = None
        if len(tokens) != len(COLUMNS):
            problem = f"expected {len(COLUMNS)} columns ({_FORMAT_HINT}), found {len(tokens)}"
        else:
            try:
                rows.append([float(t) for t in tokens])
                linenos.append(lineno)
                continue
            except ValueError:
                col = next(c for c, t in enumerate(tokens) if not _is_number(t))
                problem = f"column {col + 1} ({COLUMNS[col]}): {tokens[col]!r} is not a number"
        # Report the first problem in file order: check the rows above this line first.
        _check_values(p, rows, linenos)
        raise _fail(p, lineno, problem)
    if not rows:
        raise _fail(p, None, "file is empty: no particle rows (expected one particle per line: " + _FORMAT_HINT + ")")
    _check_values(p, rows, linenos)
    data = np.asarray(rows, dtype=np.float64)
    return ParticleTable(
        positions=np.ascontiguousarray(data[:, 0:3]),
        velocities=np.ascontiguousarray(data[:, 3:6]),
        masses=np.ascontiguousarray(data[:, 6]),
        densities=np.ascontiguousarray(data[:, 7]),
        pressures=np.ascontiguousarray(data[:, 8]),
        source=str(p),
    )


def write_lab_planet(path: str | os.PathLike, table: ParticleTable) -> None:
    """Write ``table`` in the lab's format (``%.6e``, one space apart, one particle per line).

    Written atomically (temporary file, then rename), so ``path`` holds either its old content
    or the complete new file. Values are rounded to 7 significant digits, like the lab's files.
    Raises ``ValueError`` for inconsistent shapes or values that :func:`read_lab_planet` would
    reject (non-finite, or m, rho, p not > 0), so every file written can be read back.
    """
    pos = np.asarray(table.positions, dtype=np.float64)
    vel = np.asarray(table.velocities, dtype=np.float64)
    cols = [np.asarray(a, dtype=np.float64) for a in (table.masses, table.densities, table.pressures)]
    n = pos.shape[0] if pos.ndim == 2 else -1
    if pos.shape != (n, 3) or vel.shape != (n, 3) or any(c.shape != (n,) for c in cols):
        raise ValueError(
            "particle table shapes do not match: positions "
            f"{pos.shape}, velocities {vel.shape}, masses {cols[0].shape}, "
            f"densities {cols[1].shape}, pressures {cols[2].shape}; need (N, 3), (N, 3), (N,) ×3"
        )
    if n == 0:
        raise ValueError("particle table is empty; a planet file needs at least one particle")
    data = np.column_stack([pos, vel, *cols])
    if not np.all(np.isfinite(data)):
        row = int(np.argmax(~np.all(np.isfinite(data), axis=1)))
        raise ValueError(f"particle {row}: non-finite value; all values must be finite")
    for col, name in _POSITIVE.items():
        bad = ~(data[:, col] > 0.0)
        if bad.any():
            row = int(np.argmax(bad))
            raise ValueError(f"particle {row}: {name} {data[row, col]!r} must be > 0")
    line = " ".join(["%.6e"] * len(COLUMNS))
    text = "\n".join(line % tuple(r) for r in data.tolist()) + "\n"
    atomic_write_text(path, text)
