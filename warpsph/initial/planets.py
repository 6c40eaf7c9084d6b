"""Gas planets: one or two bodies, each a relaxed polytrope, a lab planet file or a snapshot.

Sources (``initial.bodies[k].source``):

``polytrope``  An isentropic gas sphere: the Lane-Emden polytrope of index n (default
               1/(gamma-1)) with the body's mass and radius (warpsph.initial.polytrope), sampled
               by N equal-mass particles whose enclosed mass follows M(<r); internal energy from
               the EOS with the SPH density, e_i = K rho_i^(1/n)/(gamma-1) (p = K rho^(1+1/n)).
``lab_file``   The SPH lab's text format (x y z vx vy vz m rho p, SI; warpsph.initial.planet_files).
               Each particle keeps its adiabat A_i = p_i/rho_i^gamma.
``snapshot``   A warpsph (SWIFT-layout) HDF5 snapshot, e.g. a relaxed planet from the cache or a
               run's output; taken as it is (positions, velocities, masses, h, internal energy).

Polytrope and lab-file bodies are relaxed first (warpsph.initial.relax: damped, isentropic evolution for
``relax.dynamical_times`` t_dyn, then at rest). With ``relax.cache`` the relaxed body is written
as an ordinary warpsph snapshot (SI units) to the cache folder, named by a hash of everything that
determines it, and reused by later runs:

    relax.cache_dir  (relative to the scene file), else $WARPSPH_CACHE_DIR, else
    ~/.cache/warpsph/relaxed/   ->   planet-<hash16>.hdf5

Nothing is written into the run's output folder. Any cached file may be named as a
``source: snapshot`` body.

Placement: each body is centred on its centre of mass at rest. Two bodies are put in the
centre-of-mass frame with body 1 at D = (sqrt(d^2 - b^2), b, 0) from body 0 (d = separation,
b = impact parameter) moving towards it at V = (-v, 0, 0) (v = relative_speed, default
sqrt(2 G (M0 + M1) / d), the parabolic approach that meets at about the mutual escape speed
sqrt(2 G (M0 + M1)/(R0 + R1))). Then each body's spin (solid-body rotation about its centre) and
its own position/velocity offsets are added.

Internal units (units.py): G = 1, length = the first body's radius (a polytrope's surface radius,
or the largest particle distance from the centre for a file), mass = the first body's mass.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from warpsph.config.params import BodyParams, Params, SmoothingParams
from warpsph.config.units import Units, gravitational_units
from warpsph.model.state import InitialParticles

from ..errors import SceneError
from .setup import Setup
from .smoothing import initial_smoothing_length

#: Bump when the relaxation or placement changes, so that old cached planets are not reused.
RELAX_VERSION = 2


@dataclass
class Body:
    """One body in SI units, centred on its centre of mass, bulk velocity removed."""

    positions: np.ndarray
    velocities: np.ndarray
    masses: np.ndarray
    internal_energy: np.ndarray | None  # None: set from the adiabat with the SPH density
    smoothing_length: np.ndarray  # initial guess (adaptive) [m]
    entropy: np.ndarray | None  # A_i of p = A rho^Gamma [SI], None for snapshots
    gamma_poly: float
    radius: float  # polytrope radius, or the largest particle distance [m]
    relaxable: bool
    key: dict  # what determines the body (for the cache hash)

    @property
    def mass(self) -> float:
        return float(np.sum(self.masses))

    @property
    def extent(self) -> float:
        return float(np.max(np.linalg.norm(self.positions, axis=1)))


def _notice(message: str) -> None:
    print(f"warpsph: {message}", file=sys.stderr, flush=True)


def _centre(x, v, m):
    M = np.sum(m)
    return x - np.sum(m[:, None] * x, axis=0) / M, v - np.sum(m[:, None] * v, axis=0) / M


def _resolve_file(params: Params, body: BodyParams) -> Path:
    path = Path(body.file).expanduser()
    if not path.is_absolute():
        path = params.base_dir / path
    return path


def _file_digest(path: Path) -> str:
    """sha256 of a file, read in pieces (a snapshot may be larger than the data read from it)."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for piece in iter(lambda: f.read(1 << 20), b""):
            digest.update(piece)
    return digest.hexdigest()


def _polytrope_body(params: Params, k: int, body: BodyParams) -> Body:
    from .polytrope import build_polytrope, place_particles

    gamma = params.gas.gamma
    G = params.gravity.G
    n = body.polytropic_index
    if n is None:
        n = 1.0 / (gamma - 1.0)
        if not n < 5.0:
            raise SceneError(
                f"initial.bodies[{k}].polytropic_index: the default 1/(gamma-1) = {n:g} has no finite surface "
                "(needs gamma > 1.2); set an index < 5"
            )
    try:
        poly = build_polytrope(n, body.mass, body.radius, G)
    except ValueError as exc:
        raise SceneError(f"initial.bodies[{k}]: {exc}") from None
    N = body.particles
    x = place_particles(poly, N, seed=body.seed)
    m = np.full(N, poly.mass / N)
    rho = poly.density(np.linalg.norm(x, axis=1))
    rho = np.maximum(rho, 1e-3 * poly.mean_density)
    h = initial_smoothing_length(params.hydro.smoothing.eta, m, rho)
    K = poly.K if n > 0 else None
    if K is None:
        raise SceneError(f"initial.bodies[{k}].polytropic_index: n = 0 (incompressible) is not a gas; use n > 0")
    key = {"source": "polytrope", "n": n, "mass": body.mass, "radius": body.radius, "particles": N, "seed": body.seed}
    return Body(x, np.zeros_like(x), m, None, h, np.full(N, K), 1.0 + 1.0 / n, poly.radius, True, key)


def _lab_body(params: Params, k: int, body: BodyParams) -> Body:
    from .planet_files import read_lab_planet

    path = _resolve_file(params, body)
    try:
        table = read_lab_planet(path)
    except SceneError as exc:
        raise SceneError(f"initial.bodies[{k}].file: {exc}") from None
    gamma = params.gas.gamma
    x, v = _centre(table.positions, table.velocities, table.masses)
    m = table.masses
    h = initial_smoothing_length(params.hydro.smoothing.eta, m, table.densities)
    A = table.pressures / table.densities**gamma
    e = table.internal_energy(gamma)
    key = {"source": "lab_file", "sha256": _file_digest(path)}
    b = Body(x, v, m, e, h, A, gamma, float(np.max(np.linalg.norm(x, axis=1))), True, key)
    return b


_CGS = {
    "length": ("Unit length in cgs (U_L)", 100.0),
    "mass": ("Unit mass in cgs (U_M)", 1000.0),
    "time": ("Unit time in cgs (U_t)", 1.0),
}


def _snapshot_body(params: Params, k: int, body: BodyParams) -> Body:
    from ..io.snapshot import read_snapshot

    path = _resolve_file(params, body)
    try:
        snap = read_snapshot(path)
    except SceneError as exc:
        raise SceneError(f"initial.bodies[{k}].file: {exc}") from None
    if snap["dimension"] != 3:
        raise SceneError(f"initial.bodies[{k}].file: {path}: a {snap['dimension']}-D snapshot; planets need a 3-D one")
    # scene units of the snapshot -> SI, from SWIFT's /Units (cgs factors); no /Units = SI
    f = {}
    for name, (attr, si) in _CGS.items():
        value = snap["units"].get(attr, si)
        try:
            f[name] = float(value) / si
        except (TypeError, ValueError):
            raise SceneError(f"initial.bodies[{k}].file: {path}: /Units attribute {attr!r} is not a number") from None
        if not (math.isfinite(f[name]) and f[name] > 0):
            raise SceneError(
                f"initial.bodies[{k}].file: {path}: /Units/@{attr}: {value!r}; a unit is a finite number > 0"
            )
    for name in ("positions", "velocities"):
        if np.shape(snap[name])[1:] != (3,):
            dataset = "Coordinates" if name == "positions" else "Velocities"
            raise SceneError(
                f"initial.bodies[{k}].file: {path}: /PartType0/{dataset}: shape {np.shape(snap[name])}; "
                "a planet needs (N, 3)"
            )
    L, M, T = f["length"], f["mass"], f["time"]
    m = np.asarray(snap["masses"], dtype=np.float64) * M
    if np.any(m <= 0):
        raise SceneError(f"initial.bodies[{k}].file: {path}: /PartType0/Masses must be > 0")
    x = np.asarray(snap["positions"], dtype=np.float64).reshape(-1, 3) * L
    v = np.asarray(snap["velocities"], dtype=np.float64).reshape(-1, 3) * (L / T)
    x, v = _centre(x, v, m)
    e = np.asarray(snap["internal_energy"], dtype=np.float64) * (L / T) ** 2
    if np.any(e < 0):
        raise SceneError(f"initial.bodies[{k}].file: {path}: /PartType0/InternalEnergies must be >= 0")
    h = np.asarray(snap["smoothing_length"], dtype=np.float64) * L
    if np.any(h <= 0):
        raise SceneError(f"initial.bodies[{k}].file: {path}: /PartType0/SmoothingLengths must be > 0")
    key = {"source": "snapshot", "sha256": _file_digest(path)}
    return Body(x, v, m, e, h, None, params.gas.gamma, float(np.max(np.linalg.norm(x, axis=1))), False, key)


def load_body(params: Params, k: int) -> Body:
    """Body k of the scene in SI units, before relaxation."""
    body = params.initial.bodies[k]
    source = body.source
    try:
        with np.errstate(all="ignore"):  # overflow is reported by _check_body, not as a warning
            if source == "polytrope":
                loaded = _polytrope_body(params, k, body)
            elif source == "lab_file":
                loaded = _lab_body(params, k, body)
            else:
                loaded = _snapshot_body(params, k, body)
    except ArithmeticError as exc:  # e.g. a radius of 1e-300 m
        what = (
            f"mass {body.mass:.3g} kg and radius {body.radius:.3g} m"
            if source == "polytrope"
            else f"the values of {body.file}"
        )
        raise SceneError(
            f"initial.bodies[{k}]: {what} leave floating-point range ({exc.__class__.__name__} while building the body)"
        ) from None
    _check_body(params, k, loaded)
    return loaded


#: Fewest particles of a body (as for the polytrope source's particles key).
MIN_BODY_PARTICLES = 10


def _check_body(params: Params, k: int, body: Body) -> None:
    """Refuse a body that cannot be simulated: too few particles, particles at one point, or
    values that leave floating-point range in the body's own units (length R, mass M, G = 1)."""
    where = f"initial.bodies[{k}]" + ("" if body.key.get("source") == "polytrope" else ".file")
    n = len(body.masses)
    if n < MIN_BODY_PARTICLES:
        raise SceneError(f"{where}: {n} particle(s); a body needs at least {MIN_BODY_PARTICLES}")
    with np.errstate(all="ignore"):
        arrays = {
            "position": body.positions,
            "velocity": body.velocities,
            "mass": body.masses,
            "smoothing length": body.smoothing_length,
        }
        for name, values in arrays.items():
            if not np.all(np.isfinite(values)):
                raise SceneError(
                    f"{where}: a particle {name} is not finite in the centre-of-mass frame (the body's values leave "
                    "floating-point range)"
                )
        distinct = len(np.unique(body.positions, axis=0))
        if distinct < n:
            raise SceneError(f"{where}: {n - distinct + 1} particles share one position; every particle needs its own")
        radius, mass = body.radius, body.mass
        u = _body_units(body, params.gravity.G) if radius > 0 and mass > 0 and math.isfinite(radius * mass) else None
        scales = (
            (u.length, u.mass, u.time, u.velocity, u.specific_energy, u.density, u.pressure, u.energy) if u else (0.0,)
        )
        if not all(math.isfinite(f) and f > 0 and math.isfinite(1.0 / f) for f in scales):
            raise SceneError(
                f"{where}: radius {radius:.3g} m and mass {mass:.3g} kg put the body's units out of floating-point "
                "range (its dynamical time, energy or pressure scale is 0 or infinite)"
            )
        internal = (body.positions / u.length, body.masses / u.mass, body.smoothing_length / u.length)
        if not all(np.all(np.isfinite(a)) and np.all(np.abs(a) < 1e100) for a in internal):
            raise SceneError(
                f"{where}: particle values are out of floating-point range in the body's own units "
                f"(length {radius:.3g} m, mass {mass:.3g} kg)"
            )


# --------------------------------------------------------------------------- relaxation + cache


def cache_dir(params: Params) -> Path:
    """Folder of relaxed planets: relax.cache_dir, $WARPSPH_CACHE_DIR or ~/.cache/warpsph/relaxed."""
    configured = params.initial.relax.cache_dir
    if configured:
        path = Path(configured).expanduser()
        return path if path.is_absolute() else params.base_dir / path
    env = os.environ.get("WARPSPH_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "warpsph" / "relaxed"


def cache_key(params: Params, body: Body) -> str:
    """Hash of everything that determines a relaxed body (not its placement, spin or offsets):
    the name of its cache entry."""
    return hashlib.sha256(cache_key_text(params, body).encode()).hexdigest()[:16]


def cache_key_text(params: Params, body: Body) -> str:
    """Everything that determines a relaxed body, as canonical JSON (stored in its cache entry
    and compared on read: a hash names the file, the text proves what it was made for). The
    hydro section is written key for key as the scene has it, so that entries made before
    stay valid."""
    relax = params.initial.relax
    integ = params.integrator
    hydro = json.loads(json.dumps(dataclasses.asdict(params.hydro)))
    if hydro["smoothing"]["mode"] != "constant":
        hydro["smoothing"].pop("length", None)
    key = {
        "version": RELAX_VERSION,
        "body": body.key,
        "gamma": params.gas.gamma,
        "G": params.gravity.G,
        "hydro": hydro,
        "courant": integ.courant,
        "force_factor": integ.force_factor,
        "dynamical_times": relax.dynamical_times,
        "max_dynamical_times": relax.max_dynamical_times,
        "settled_kinetic_energy": relax.settled_kinetic_energy,
        "settled_r90_change": relax.settled_r90_change,
        "damping_time": relax.damping_time,
        "precision": params.scene.precision,
    }
    if params.gravity.softening != "adaptive":  # absent for adaptive: the keys of earlier caches stay valid
        key["softening"] = params.gravity.softening
    return json.dumps(key, sort_keys=True)


def _body_units(body: Body, G: float) -> Units:
    return gravitational_units(body.radius, body.mass, G)


def _to_internal(body: Body, u: Units, smoothing: SmoothingParams) -> InitialParticles:
    n = len(body.masses)
    if smoothing.mode == "constant":
        h = np.full(n, smoothing.length / u.length)
    else:
        h = body.smoothing_length / u.length
    e = np.zeros(n) if body.internal_energy is None else body.internal_energy / u.specific_energy
    return InitialParticles(
        positions=body.positions / u.length,
        velocities=body.velocities / u.velocity,
        masses=body.masses / u.mass,
        internal_energy=e,
        smoothing_length=h,
        particle_id=np.arange(n, dtype=np.int64),
    )


def _entropy_internal(body: Body, u: Units) -> np.ndarray:
    # p = A rho^Gamma: [A] = pressure / density^Gamma
    return body.entropy / (u.pressure / u.density**body.gamma_poly)


#: Group of a cache entry holding what it was made for (attributes ``key``: cache_key_text,
#: ``sha256``: :func:`_particle_digest` of its particle data); other readers ignore it.
CACHE_GROUP = "RelaxedPlanet"


def _particle_digest(datasets: dict, shift) -> str:
    """sha256 of a snapshot's /PartType0 datasets (name, dtype, shape, bytes, in DATASETS order)
    and its Header/Shift: a cache entry changed after it was written no longer matches."""
    from ..io.snapshot import DATASETS

    digest = hashlib.sha256()
    for name in DATASETS:
        data = np.ascontiguousarray(datasets[name])
        digest.update(f"{name}|{data.dtype.str}|{data.shape}|".encode())
        digest.update(data.tobytes())
    digest.update(np.ascontiguousarray(shift, dtype=np.float64).tobytes())
    return digest.hexdigest()


class _BadCacheEntry(Exception):
    """A cache entry that is not the relaxed body asked for (the message says why)."""


def _stored_digest(path: Path, key_text: str) -> None:
    """Check a cache entry's stored key against ``key_text`` and its particle data against its
    stored checksum; raise _BadCacheEntry saying what is wrong."""
    from ..io.hdf5_checks import CheckedFile
    from ..io.snapshot import DATASETS

    try:
        with CheckedFile(path, what="cached planet") as checked:
            if checked.group(f"/{CACHE_GROUP}", required=False) is None:
                raise _BadCacheEntry(f"no /{CACHE_GROUP} group (written by an earlier warpsph?)")
            stored_key = checked.attribute(f"/{CACHE_GROUP}", "key", "s", max_bytes=1 << 16)
            stored_sum = checked.attribute(f"/{CACHE_GROUP}", "sha256", "s", max_bytes=64)
            if stored_key != key_text:
                raise _BadCacheEntry(
                    f"made for another body or settings ({CACHE_GROUP}/@key differs from this body's key)"
                )
            coords = checked.dataset("/PartType0/Coordinates", "f", (None, 3))
            n = coords.shape[0]
            planned = {
                name: checked.dataset(
                    f"/PartType0/{name}", "fiu", coords.shape if name in ("Coordinates", "Velocities") else (n,)
                )
                for name in DATASETS
            }
            shift = checked.attribute("/Header", "Shift", "f", max_values=3)
            datasets = {name: checked.read(ds) for name, ds in planned.items()}
    except SceneError as exc:
        raise _BadCacheEntry(str(exc).removeprefix(f"{path}: ")) from None
    if _particle_digest(datasets, shift) != stored_sum:
        raise _BadCacheEntry(
            f"its particle data do not match its checksum ({CACHE_GROUP}/@sha256): changed after it was written"
        )


def _read_cached(path: Path, params: Params, k: int, body: Body) -> Body:
    """The relaxed body in cache entry ``path``, after checking that it was made for ``body``
    (stored key), is unchanged (checksum), and passes the checks of any body; raises
    _BadCacheEntry saying what is wrong."""
    from ..io.snapshot import read_snapshot

    _stored_digest(path, cache_key_text(params, body))
    try:
        snap = read_snapshot(path)
    except SceneError as exc:
        raise _BadCacheEntry(str(exc).removeprefix(f"{path}: ")) from None
    if len(snap["masses"]) != len(body.masses):
        raise _BadCacheEntry(f"{len(snap['masses'])} particles; this body has {len(body.masses)}")
    x = np.asarray(snap["positions"], dtype=np.float64)
    m = np.asarray(snap["masses"], dtype=np.float64)
    if not abs(float(np.sum(m)) - body.mass) <= 1e-9 * body.mass:
        raise _BadCacheEntry(f"total mass {float(np.sum(m)):.6g} kg; this body has {body.mass:.6g} kg")
    cached = Body(
        x,
        np.zeros_like(x),
        m,
        np.asarray(snap["internal_energy"], dtype=np.float64),
        np.asarray(snap["smoothing_length"], dtype=np.float64),
        body.entropy,
        body.gamma_poly,
        body.radius,
        False,
        body.key,
    )
    try:
        _check_body(params, k, cached)
    except SceneError as exc:
        raise _BadCacheEntry(str(exc).split(": ", 1)[-1]) from None
    return cached


def _write_cached(
    path: Path, params: Params, body: Body, relaxed: InitialParticles, u: Units, digest: str, report
) -> bool:
    """Save a relaxed body in the cache, with the key it was made for and the checksum of its
    particle data; False (with a notice) if it cannot be written."""
    from ..io.atomic import atomic_write_bytes
    from ..io.snapshot import snapshot_layout

    particles = {
        "positions": relaxed.positions * u.length,
        "velocities": relaxed.velocities * u.velocity,
        "masses": relaxed.masses * u.mass,
        "smoothing_length": relaxed.smoothing_length * u.length,
        "internal_energy": relaxed.internal_energy * u.specific_energy,
        "density": report["density"] * u.density,
        "pressure": report["pressure"] * u.pressure,
        "particle_id": relaxed.particle_id,
        "body": None,
    }
    meta = {
        "scene": {"name": f"relaxed-planet-{digest}"},
        "relaxed_planet": {
            "key": digest,
            "from_scene": params.scene.name,
            "body": json.dumps(body.key, sort_keys=True),
            "dynamical_times": report["dynamical_times"],
            "damping_time": params.initial.relax.damping_time,
            "steps": report["steps"],
        },
    }
    layout = snapshot_layout(particles, 0.0, 3, u, meta, None)
    part = layout.members["PartType0"].members
    stamp = layout.create_group(CACHE_GROUP)
    stamp.attrs["key"] = cache_key_text(params, body)
    stamp.attrs["sha256"] = _particle_digest(
        {name: ds.data for name, ds in part.items()}, layout.members["Header"].attrs["Shift"]
    )
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, layout.image())
    except OSError as exc:
        _notice(f"could not cache the relaxed planet in {path.parent} ({exc.strerror or exc}); continuing without")
        return False
    return True


def relaxed_body(params: Params, k: int, body: Body, device: str, memo: dict | None = None) -> Body:
    """Relax ``body`` (polytrope or lab file), or reuse its cached relaxation (or, via ``memo``,
    that of an identical body of the same scene)."""
    relax = params.initial.relax
    G = params.gravity.G
    if not body.relaxable:
        return body
    u = _body_units(body, G)
    digest = cache_key(params, body)
    if memo is not None and digest in memo:
        return memo[digest]
    if memo is not None:
        memo[digest] = out = relaxed_body(params, k, body, device)
        return out
    path = cache_dir(params) / f"planet-{digest}.hdf5"
    if relax.cache and (path.exists() or path.is_symlink()):
        try:
            return _read_cached(path, params, k, body)
        except _BadCacheEntry as exc:
            _notice(f"ignoring the cached planet {path}: {exc}; relaxing body {k} again")
    from warpsph.initial.relax import relax_body
    from warpsph.initial.relax_criterion import SettleCriterion

    particles = _to_internal(body, u, params.hydro.smoothing)
    entropy = _entropy_internal(body, u)
    t_dyn = 1.0  # sqrt(R^3/(G M)) in the body's own units
    n_dyn, n_max = relax.dynamical_times, relax.max_dynamical_times
    if n_dyn == 0 and body.internal_energy is not None:
        return body  # a lab file taken as it is (its p, rho give e)
    criterion = (
        SettleCriterion(n_dyn, n_max, relax.settled_kinetic_energy, relax.settled_r90_change) if n_dyn > 0 else None
    )
    if n_dyn > 0:
        _notice(
            f"relaxing body {k} ({len(body.masses)} particles, {n_dyn:g} to {n_max:g} t_dyn of {u.time:.4g} s, "
            "until settled)"
        )
    relaxed, report = relax_body(
        params, particles, entropy, body.gamma_poly, t_dyn, n_dyn, relax.damping_time, device, criterion, u.length
    )
    out = Body(
        relaxed.positions * u.length,
        np.zeros_like(relaxed.positions),
        relaxed.masses * u.mass,
        relaxed.internal_energy * u.specific_energy,
        relaxed.smoothing_length * u.length,
        body.entropy,
        body.gamma_poly,
        body.radius,
        False,
        body.key,
    )
    if report.verdict is not None:
        _notice(f"relaxed body {k} in {report.steps} steps, {report.verdict.reason}")
    if relax.cache and n_dyn > 0:
        if _write_cached(
            path,
            params,
            body,
            relaxed,
            u,
            digest,
            {
                "steps": report.steps,
                "dynamical_times": report.dynamical_times,
                "density": report.density,
                "pressure": report.pressure,
            },
        ):
            _notice(f"cached the relaxed body {k} as {path}")
            # Later runs start from the file, whose coordinates are stored shifted into the box
            # (SWIFT's layout) and so come back rounded in the last bit: this run starts from
            # the same bits, so that running a scene twice gives the same outputs.
            try:
                return _read_cached(path, params, k, body)
            except _BadCacheEntry as exc:  # written just now: only a file system that changes it
                _notice(f"the cached planet {path} does not read back ({exc}); using the relaxed body")
    return out


# --------------------------------------------------------------------------- placement


def _placement(params: Params, bodies: list[Body]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Centre position and bulk velocity [SI] of each body in the centre-of-mass frame."""
    init = params.initial
    if len(bodies) == 1:
        return [(np.zeros(3), np.zeros(3))]
    G = params.gravity.G
    d, b = init.separation, init.impact_parameter
    contact = bodies[0].extent + bodies[1].extent
    if not d > contact:
        raise SceneError(
            f"initial.separation: {d:g} m puts the bodies in contact at the start (their particles reach out "
            f"to {bodies[0].extent:.4g} m and {bodies[1].extent:.4g} m); use more than {contact:.4g} m"
        )
    M0, M1 = bodies[0].mass, bodies[1].mass
    M = M0 + M1
    v = init.relative_speed
    if v is None:
        v = math.sqrt(2.0 * G * M / d)
    D = np.array([math.sqrt(d * d - b * b), b, 0.0])
    V = np.array([-v, 0.0, 0.0])
    return [(-(M1 / M) * D, -(M1 / M) * V), ((M0 / M) * D, (M0 / M) * V)]


def planets_setup(params, device: str | None = None) -> Setup:
    """Initial particles of a ``planets`` scene (internal units, G = 1), relaxed and placed.
    ``params``: the run's Params (a resolved scene.Scene is turned into them first, for scripts)."""
    params = params if isinstance(params, Params) else Params.from_scene(params)
    device = device or params.scene.device
    G = params.gravity.G
    cfg = params.initial.bodies
    memo: dict = {}
    bodies = [relaxed_body(params, k, load_body(params, k), device, memo) for k in range(len(cfg))]
    units = gravitational_units(bodies[0].radius, bodies[0].mass, G)
    placements = _placement(params, bodies)
    parts = []
    for k, (body, (centre, velocity)) in enumerate(zip(bodies, placements)):
        spin = np.asarray(cfg[k].spin, dtype=np.float64)
        x = body.positions
        v = body.velocities + np.cross(spin, x) + velocity + np.asarray(cfg[k].velocity, dtype=np.float64)
        x = x + centre + np.asarray(cfg[k].position, dtype=np.float64)
        placed = Body(
            x,
            v,
            body.masses,
            body.internal_energy,
            body.smoothing_length,
            body.entropy,
            body.gamma_poly,
            body.radius,
            False,
            body.key,
        )
        parts.append(_to_internal(placed, units, params.hydro.smoothing))
    n = sum(p.count for p in parts)
    particles = InitialParticles(
        positions=np.concatenate([p.positions for p in parts]),
        velocities=np.concatenate([p.velocities for p in parts]),
        masses=np.concatenate([p.masses for p in parts]),
        internal_energy=np.concatenate([p.internal_energy for p in parts]),
        smoothing_length=np.concatenate([p.smoothing_length for p in parts]),
        particle_id=np.arange(n, dtype=np.int64),
        body=np.concatenate([np.full(p.count, k, dtype=np.int32) for k, p in enumerate(parts)]),
    )
    return Setup(particles, units, internal={"G": 1.0, "length": units.length})
