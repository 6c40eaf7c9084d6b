"""Tests for warpsph.initial.planet_files: the lab's plain-text planet format.

All files are generated here (tmp_path). One optional test reads the lab's own Planet300.dat from
the shared folder and skips when that folder is absent (a user's checkout has none).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from warpsph.errors import SceneError
from warpsph.initial.planet_files import (
    COLUMNS,
    ParticleTable,
    read_lab_planet,
    write_lab_planet,
)
from warpsph.initial.polytrope import build_polytrope, place_particles

G_SI = 6.674e-11
M_PLANET = 1.7507e27  # kg
R_PLANET = 7.0e7  # m
SHARED = Path(__file__).resolve().parents[2] / "shared"
LAB_PLANETS = SHARED / "data" / "lab-planets"

GOOD_ROW = "1.0e6 -2.0e6 3.0e6 0.0 10.0 -5.0 5.4e24 1.46e4 1.37e13"


def _polytrope_table(count=400, n=2.5, seed=0):
    poly = build_polytrope(n, M_PLANET, R_PLANET, G_SI)
    pos = place_particles(poly, count, seed=seed)
    r = np.linalg.norm(pos, axis=1)
    vel = np.random.default_rng(seed).normal(0.0, 1.0e3, size=(count, 3))
    table = ParticleTable(
        positions=pos,
        velocities=vel,
        masses=np.full(count, M_PLANET / count),
        densities=poly.density(r),
        pressures=poly.pressure(r),
        source="polytrope n=2.5",
    )
    return poly, table


def test_round_trip_of_placed_polytrope(tmp_path):
    poly, table = _polytrope_table()
    path = tmp_path / "planet.dat"
    write_lab_planet(path, table)
    back = read_lab_planet(path)
    assert back.source == str(path)
    assert len(back) == len(table) == 400
    # %.6e keeps 7 significant digits: relative rounding <= 5e-7.
    for name in ("positions", "velocities", "masses", "densities", "pressures"):
        got, want = getattr(back, name), getattr(table, name)
        assert got.shape == want.shape and got.dtype == np.float64
        np.testing.assert_allclose(got, want, rtol=5.1e-7, atol=0, err_msg=name)
    assert back.total_mass == pytest.approx(M_PLANET, rel=1e-6)
    # Every row lies on the isentrope p = K ρ^(1+1/n) of the polytrope (to the file's rounding).
    np.testing.assert_allclose(back.pressures / back.densities**1.4, poly.K, rtol=2e-6)
    e = back.internal_energy(1.4)
    np.testing.assert_allclose(e, back.pressures / (0.4 * back.densities), rtol=1e-15)


def test_written_text_matches_the_lab_format(tmp_path):
    _, table = _polytrope_table(count=51)
    path = tmp_path / "planet.dat"
    write_lab_planet(path, table)
    text = path.read_text()
    assert text.endswith("\n")
    lines = text.splitlines()
    assert len(lines) == 51
    number = r"-?\d\.\d{6}e[+-]\d{2,3}"
    row = re.compile(rf"^{number}( {number}){{8}}$")
    assert all(row.match(line) for line in lines), lines[0]
    # Atomic write: no temporary file is left behind; overwriting replaces the content.
    _, other = _polytrope_table(count=10)
    write_lab_planet(path, other)
    assert len(path.read_text().splitlines()) == 10
    assert sorted(p.name for p in tmp_path.iterdir()) == ["planet.dat"]


def test_reader_accepts_blank_lines_tabs_and_extra_spaces(tmp_path):
    path = tmp_path / "loose.dat"
    path.write_text("\n  " + GOOD_ROW.replace(" ", "\t") + "  \n\n" + GOOD_ROW.replace(" ", "   ") + "\n\n")
    table = read_lab_planet(path)
    assert len(table) == 2
    np.testing.assert_array_equal(table.positions[0], [1.0e6, -2.0e6, 3.0e6])
    np.testing.assert_array_equal(table.velocities[1], [0.0, 10.0, -5.0])
    assert table.masses[0] == 5.4e24 and table.densities[0] == 1.46e4
    assert table.pressures[1] == 1.37e13


def _write(tmp_path, lines):
    path = tmp_path / "bad.dat"
    path.write_text("\n".join(lines) + "\n")
    return path


# (lines of the file, 1-based line reported, words the message must contain)
BAD_FILES = {
    "too few columns": ([GOOD_ROW, "1 2 3 4 5 6 7 8"], 2, ["expected 9 columns", "found 8"]),
    "too many columns": ([GOOD_ROW + " 1.0"], 1, ["expected 9 columns", "found 10"]),
    "header line": (["x y z vx vy vz m rho p", GOOD_ROW], 1, ["column 1 (x)", "'x'", "not a number"]),
    "not a number": (
        [GOOD_ROW, "", GOOD_ROW.replace("1.46e4", "1.4.6")],
        3,
        ["column 8 (rho)", "'1.4.6'", "not a number"],
    ),
    "nan": ([GOOD_ROW, GOOD_ROW.replace("10.0", "nan")], 2, ["column 5 (vy)", "nan", "finite"]),
    "inf": ([GOOD_ROW.replace("1.0e6", "inf")], 1, ["column 1 (x)", "inf", "finite"]),
    "minus inf": ([GOOD_ROW, GOOD_ROW, GOOD_ROW.replace("1.37e13", "-inf")], 3, ["column 9 (p)", "-inf", "finite"]),
    "zero mass": ([GOOD_ROW.replace("5.4e24", "0.0")], 1, ["column 7 (m)", "mass", "> 0"]),
    "negative mass": ([GOOD_ROW, GOOD_ROW.replace("5.4e24", "-5.4e24")], 2, ["mass", "-5.4e+24 kg", "> 0"]),
    "zero density": ([GOOD_ROW.replace("1.46e4", "0")], 1, ["column 8 (rho)", "density", "> 0"]),
    "negative pressure": (
        [GOOD_ROW, GOOD_ROW.replace("1.37e13", "-1.37e13")],
        2,
        ["column 9 (p)", "pressure", "Pa", "> 0"],
    ),
    "first problem wins": ([GOOD_ROW, GOOD_ROW.replace("5.4e24", "-1"), "1 2 3"], 2, ["mass"]),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_rows_raise_scene_error_with_line_number(tmp_path, case):
    lines, lineno, words = BAD_FILES[case]
    path = _write(tmp_path, lines)
    with pytest.raises(SceneError) as info:
        read_lab_planet(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: line {lineno}: "), msg
    for word in words:
        assert word in msg, (word, msg)


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.dat"
    with pytest.raises(SceneError, match="no such planet file") as info:
        read_lab_planet(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("content", ["", "\n\n   \n"])
def test_empty_file(tmp_path, content):
    path = tmp_path / "empty.dat"
    path.write_text(content)
    with pytest.raises(SceneError, match="empty") as info:
        read_lab_planet(path)
    assert str(info.value).startswith(str(path)) and "x y z vx vy vz m rho p" in str(info.value)


def test_directory_and_binary_file(tmp_path):
    with pytest.raises(SceneError, match="not a regular file"):
        read_lab_planet(tmp_path)
    path = tmp_path / "binary.dat"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(SceneError, match="not a text file"):
        read_lab_planet(path)


def test_scene_error_is_a_value_error(tmp_path):
    with pytest.raises(ValueError):
        read_lab_planet(tmp_path / "nowhere.dat")


def test_writer_refuses_what_the_reader_would_reject(tmp_path):
    _, table = _polytrope_table(count=20)
    path = tmp_path / "out.dat"
    bad_shape = ParticleTable(table.positions, table.velocities[:5], table.masses, table.densities, table.pressures)
    with pytest.raises(ValueError, match="shapes"):
        write_lab_planet(path, bad_shape)
    nonfinite = ParticleTable(table.positions.copy(), table.velocities, table.masses, table.densities, table.pressures)
    nonfinite.positions[3, 1] = math.nan
    with pytest.raises(ValueError, match="particle 3"):
        write_lab_planet(path, nonfinite)
    negative = ParticleTable(table.positions, table.velocities, table.masses, table.densities, -table.pressures)
    with pytest.raises(ValueError, match="pressure"):
        write_lab_planet(path, negative)
    empty = ParticleTable(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0), np.zeros(0))
    with pytest.raises(ValueError, match="empty"):
        write_lab_planet(path, empty)
    assert not path.exists()


def test_columns_constant():
    assert COLUMNS == ("x", "y", "z", "vx", "vy", "vz", "m", "rho", "p")


@pytest.mark.skipif(
    not (LAB_PLANETS / "Planet300.dat").is_file(),
    reason=f"lab planet files not present at {LAB_PLANETS} (the shared folder "
    "exists only in the development workspace, not in a user's checkout)",
)
def test_reads_the_labs_planet300(tmp_path):
    src = LAB_PLANETS / "Planet300.dat"
    table = read_lab_planet(src)
    assert len(table) == 301
    assert table.total_mass == pytest.approx(1.7507e27, rel=1e-3)
    assert np.all(table.velocities == 0.0)
    k = table.pressures / table.densities**1.4  # γ = 1.4 isentrope (README)
    np.testing.assert_allclose(k, 2.0e7, rtol=0.02)
    assert np.linalg.norm(table.positions, axis=1).max() == pytest.approx(5.9e7, rel=0.01)
    # Writing it back reproduces the lab's file byte for byte (same %.6e format).
    out = tmp_path / "copy.dat"
    write_lab_planet(out, table)
    assert out.read_bytes() == src.read_bytes()
