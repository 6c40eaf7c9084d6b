"""Axis, colour-bar and time labels in the units a run wrote (its first snapshot's /Units)."""

from __future__ import annotations

from dataclasses import dataclass

# Dimensions of each quantity as exponents of (length, mass, time).
DIMENSIONS: dict[str, tuple[int, int, int]] = {
    "density": (-3, 1, 0),
    "surface_density": (-2, 1, 0),
    "pressure": (-1, 1, -2),
    "internal_energy": (2, 0, -2),
    "velocity": (1, 0, -1),
    "speed": (1, 0, -1),
    "mass": (0, 1, 0),
    "smoothing_length": (1, 0, 0),
    "x": (1, 0, 0),
    "position": (1, 0, 0),
    "time": (0, 0, 1),
}

# Named SI units for the usual quantities, used when the run is in m, kg, s.
_SI_NAMES = {"pressure": "Pa", "internal_energy": "J/kg"}

_DIMENSIONLESS = {"", "1", "none", "dimensionless"}


def _power(unit: str, exp: int) -> str:
    return unit if exp == 1 else f"{unit}^{exp}"


@dataclass(frozen=True)
class Units:
    """Base units of a run, as the strings written in a snapshot's /Units attrs."""

    length: str = "1"
    mass: str = "1"
    time: str = "1"

    @property
    def is_si(self) -> bool:
        return (self.length, self.mass, self.time) == ("m", "kg", "s")

    @property
    def dimensionless(self) -> bool:
        return all(u.strip().lower() in _DIMENSIONLESS for u in (self.length, self.mass, self.time))

    def unit_of(self, quantity: str) -> str:
        """Unit string of ``quantity`` ('' when dimensionless or unknown), e.g. 'kg/m^3'."""
        if quantity not in DIMENSIONS:
            return ""
        if self.is_si and quantity in _SI_NAMES:
            return _SI_NAMES[quantity]
        num, den = [], []
        for base, exp in zip((self.mass, self.length, self.time), _reorder(DIMENSIONS[quantity]), strict=True):
            if exp == 0 or base.strip().lower() in _DIMENSIONLESS:
                continue
            (num if exp > 0 else den).append(_power(base, abs(exp)))
        if not num and not den:
            return ""
        top = " ".join(num) if num else "1"
        if not den:
            return top
        bottom = den[0] if len(den) == 1 else "(" + " ".join(den) + ")"
        return f"{top}/{bottom}"

    def label(self, quantity: str) -> str:
        """'density [kg/m^3]', 'internal energy [J/kg]', or the bare name when dimensionless."""
        name = quantity.replace("_", " ")
        unit = self.unit_of(quantity)
        return f"{name} [{unit}]" if unit else name


def _reorder(dims: tuple[int, int, int]) -> tuple[int, int, int]:
    """(length, mass, time) exponents -> (mass, length, time), the order units are written in."""
    length, mass, time = dims
    return mass, length, time


# Readable time units for runs in seconds: (name, seconds), chosen from the largest time shown.
_TIME_SCALES = (("s", 1.0), ("min", 60.0), ("h", 3600.0), ("d", 86400.0))


@dataclass(frozen=True)
class TimeFormatter:
    """Formats simulated times for frame labels, in one unit for a whole movie.

    With ``time_unit == "s"`` the unit is s, min, h or d, picked from ``t_max`` (the largest
    time that will be shown) so that it reads as a number of order 1..100.
    """

    time_unit: str = "1"
    t_max: float = 0.0

    @property
    def unit_and_scale(self) -> tuple[str, float]:
        unit = self.time_unit.strip()
        if unit == "s":
            t = abs(self.t_max)
            name, scale = "s", 1.0
            for cand, sec in _TIME_SCALES:
                if t >= 2.0 * sec:
                    name, scale = cand, sec
            return name, scale
        if unit.lower() in _DIMENSIONLESS:
            return "", 1.0
        return unit, 1.0

    def __call__(self, t: float) -> str:
        unit, scale = self.unit_and_scale
        v = t / scale
        digits = 3 if abs(self.t_max / scale) < 1 else 2 if abs(self.t_max / scale) < 10 else 1
        if abs(self.t_max / scale) >= 1000:
            digits = 0
        text = f"t = {v:.{digits}f}"
        return f"{text} {unit}" if unit else text
