"""Scene files: YAML -> validated, defaults-filled, read-only configuration.

A scene is sectioned YAML. Every key has a default, a type and a range in SCHEMA below (one
comment per key); a scene file holds only what differs. Optional sections (``gravity``,
``verification``, ``render``) switch their physics or feature on by being present, as in SWIFT.
Every error is a :class:`SceneError` whose one-line message names the dotted key path and what is
allowed; nothing is simulated or written before the whole scene has validated.
"""

from __future__ import annotations

import copy
import difflib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from warpsph.config.params import INITIAL_PARAMS, VerificationParams
from warpsph.config.scheme import support_radius_factor
from warpsph.config.yaml_safe import dumps, load_file, loads, short
from warpsph.errors import SceneError

REQUIRED = object()  # marker: the key has no default


@dataclass(frozen=True)
class Key:
    """One scene value: its type, default, allowed range and meaning."""

    kind: str  # float | int | bool | str | choice | pair | float_or_adaptive | list | map
    default: Any
    doc: str
    choices: tuple = ()
    gt: float | None = None  # value must be > gt
    ge: float | None = None  # value must be >= ge
    le: float | None = None  # value must be <= le
    nullable: bool = False


@dataclass(frozen=True)
class Section:
    """A mapping of keys. ``optional`` sections are None unless the scene names them."""

    keys: dict
    doc: str = ""
    optional: bool = False


@dataclass(frozen=True)
class Union:
    """A section whose keys depend on its ``kind`` value (e.g. ``initial``)."""

    variants: dict  # kind -> Section
    default_kind: str | None = None
    doc: str = ""


def _state_section(density: float, pressure: float) -> Section:
    return Section(
        {
            "density": Key("float", density, "mass density [scene units]", gt=0.0),
            "pressure": Key("float", pressure, "pressure [scene units]", gt=0.0),
            "velocity": Key("float", 0.0, "velocity along x [scene units]"),
        }
    )


PLANET_BODY = Section(
    {
        "source": Key("choice", "polytrope", "how the planet is made", choices=("polytrope", "lab_file", "snapshot")),
        "file": Key("str", None, "lab planet file or warpsph snapshot (relative to the scene file)", nullable=True),
        "particles": Key("int", 300, "particle count (polytrope source)", ge=10),
        "mass": Key("float", 1.7507e27, "planet mass [kg]", gt=0.0),
        "radius": Key(
            "float",
            7.0e7,
            "polytrope surface radius [m]; 7e7 puts 300 particles out to 5.9e7 m like the lab's Planet300.dat",
            gt=0.0,
        ),
        "polytropic_index": Key(
            "float",
            None,
            "polytrope index n (0 <= n < 5); default 1/(gamma-1), the isentropic one",
            nullable=True,
            ge=0.0,
        ),
        "seed": Key("int", 0, "seed of the particle placement (polytrope source)", ge=0),
        "position": Key("list", [0.0, 0.0, 0.0], "centre offset [m] (added after the centre-of-mass frame is set)"),
        "velocity": Key("list", [0.0, 0.0, 0.0], "bulk velocity [m/s]"),
        "spin": Key("list", [0.0, 0.0, 0.0], "angular velocity vector [rad/s]"),
    }
)


SCHEMA = Section(
    {
        "scene": Section(
            {
                "name": Key("str", "unnamed", "short name used in messages and file headers"),
                "description": Key("str", "", "free text"),
                "precision": Key(
                    "choice", "float64", "floating-point type of all particle arrays", choices=("float64", "float32")
                ),
                "device": Key("str", "cpu", "Warp device: cpu or cuda:N"),
            }
        ),
        "units": Section(
            {
                "system": Key(
                    "choice", "dimensionless", "units the scene is written in", choices=("dimensionless", "SI")
                ),
            }
        ),
        "gas": Section(
            {
                "gamma": Key("float", 1.4, "adiabatic index of the ideal gas, p = (gamma-1) rho e (7)", gt=1.0),
            }
        ),
        "initial": Union(
            {
                "riemann_tube": Section(
                    {
                        "x_range": Key("pair", [-0.6, 0.6], "tube ends [x_lo, x_hi]"),
                        "interface": Key("float", 0.0, "position of the initial discontinuity"),
                        "particles": Key("int", 400, "total particle count (equal masses)", ge=4),
                        "boundary": Key(
                            "choice",
                            "free",
                            "tube ends: free (no boundary particles, as in the report), or periodic: "
                            "the tube and its mirror image about x_hi in a periodic box of length 2 (x_hi - x_lo): "
                            "two interfaces, no ends, 2 x particles in all, placed cell-centred",
                            choices=("free", "periodic"),
                        ),
                        "left": _state_section(1.0, 1.0),
                        "right": _state_section(0.25, 0.1795),
                    },
                    doc="1-D Riemann problem; particles spaced m/rho on each side (Liu & Liu layout)",
                ),
                "planets": Section(
                    {
                        "bodies": Key("list", REQUIRED, "one or two planet sections (see PLANET_BODY)"),
                        "separation": Key(
                            "float",
                            None,
                            "centre distance [m] at the start, two bodies (must exceed their particle extents)",
                            nullable=True,
                            gt=0.0,
                        ),
                        "impact_parameter": Key(
                            "float",
                            0.0,
                            "offset [m] across the line of approach at the start (along y; approach along x)",
                            ge=0.0,
                        ),
                        "relative_speed": Key(
                            "float",
                            None,
                            "approach speed [m/s] at the start; default sqrt(2 G M / separation), "
                            "the parabolic approach that meets at the mutual escape speed",
                            nullable=True,
                            ge=0.0,
                        ),
                        "relax": Section(
                            {
                                "dynamical_times": Key(
                                    "float",
                                    5.0,
                                    "least damped relaxation length in t_dyn = sqrt(R^3/GM) (polytrope and lab_file "
                                    "sources; 0 = none); it goes on until settled (below), up to max_dynamical_times",
                                    ge=0.0,
                                ),
                                "max_dynamical_times": Key(
                                    "float",
                                    30.0,
                                    "cap on the relaxation length in t_dyn (>= dynamical_times; equal to it: "
                                    "a fixed length)",
                                    ge=0.0,
                                ),
                                "settled_kinetic_energy": Key(
                                    "float",
                                    3.0e-5,
                                    "settled when the kinetic energy is below this many G M^2/R ...",
                                    ge=0.0,
                                ),
                                "settled_r90_change": Key(
                                    "float",
                                    1.0e-3,
                                    "... and r90 changes by less than this fraction per t_dyn over the last two "
                                    "t_dyn (warpsph/initial/relax_criterion.py)",
                                    ge=0.0,
                                ),
                                "damping_time": Key(
                                    "float",
                                    0.5,
                                    "velocities decay as exp(-t / (damping_time t_dyn)) while relaxing",
                                    gt=0.0,
                                ),
                                "cache": Key("bool", True, "save the relaxed planet as a snapshot and reuse it"),
                                "cache_dir": Key(
                                    "str",
                                    None,
                                    "folder of relaxed planets (relative to the scene file); "
                                    "default $WARPSPH_CACHE_DIR or ~/.cache/warpsph/relaxed",
                                    nullable=True,
                                ),
                            }
                        ),
                    },
                    doc="one or two gas planets",
                ),
                "sedov_blast": Section(
                    {
                        "particles": Key("int", 32768, "particle count (a cubic lattice: the nearest cube)", ge=8),
                        "box_size": Key("float", 1.0, "side of the cube, centred on the origin", gt=0.0),
                        "density": Key("float", 1.0, "ambient density rho0", gt=0.0),
                        "energy": Key(
                            "float", 1.0, "blast energy E, deposited kernel-weighted around the centre", gt=0.0
                        ),
                        "ambient_pressure": Key(
                            "float", 1.0e-6, "pressure of the undisturbed gas (the exact solution assumes 0)", gt=0.0
                        ),
                    },
                    doc="3-D Sedov-Taylor point explosion in a uniform cube (initial/sedov_blast.py)",
                ),
                "sod_box": Section(
                    {
                        "x_range": Key(
                            "pair",
                            [-0.5, 0.5],
                            "tube ends [x_lo, x_hi]; with its mirror image the box is periodic over 2 (x_hi - x_lo)",
                        ),
                        "interface": Key(
                            "float", 0.0, "position of the initial discontinuity (the mirror one at 2 x_hi - interface)"
                        ),
                        "cross_section": Key("float", 0.1, "side L of the periodic box in y and z", gt=0.0),
                        "particles": Key(
                            "int", 20000, "particle count in the box (about: both lattices must tile it)", ge=16
                        ),
                        "jitter": Key(
                            "float",
                            0.15,
                            "random displacement of each lattice point, up to this fraction of its spacing per axis "
                            "(the bare lattice stalls the rarefaction)",
                            ge=0.0,
                            le=0.5,
                        ),
                        "seed": Key("int", 0, "seed of the jitter", ge=0),
                        "left": _state_section(1.0, 1.0),
                        "right": _state_section(0.125, 0.1),
                    },
                    doc="Riemann problem in a periodic 3-D box, equal masses on two cubic lattices "
                    "(initial/sod_box.py)",
                ),
                "evrard_sphere": Section(
                    {
                        "particles": Key(
                            "int", 5000, "particle count (about; a stretched cubic lattice inside the sphere)", ge=8
                        ),
                        "mass": Key("float", 1.0, "sphere mass M", gt=0.0),
                        "radius": Key("float", 1.0, "sphere radius R", gt=0.0),
                        "thermal_energy": Key("float", 0.05, "specific internal energy in units of G M / R", gt=0.0),
                    },
                    doc="Evrard (1988) collapse: rho = M / (2 pi R^2 r), at rest, cold (initial/evrard.py)",
                ),
            },
            default_kind="riemann_tube",
        ),
        "hydro": Section(
            {
                "kernel": Key(
                    "choice",
                    "cubic_spline",
                    "smoothing kernel: cubic_spline (M4, eq. 1, support 2h), quintic_spline (M6, support 3h), "
                    "wendland_c2 or wendland_c4 (support 2h)",
                    choices=("cubic_spline", "quintic_spline", "wendland_c2", "wendland_c4"),
                ),
                "smoothing": Section(
                    {
                        "mode": Key(
                            "choice",
                            None,
                            "constant h, or adaptive h = eta (m/rho)^(1/d) with grad-h terms; "
                            "default constant for tubes, adaptive for planets",
                            choices=("constant", "adaptive"),
                            nullable=True,
                        ),
                        "length": Key(
                            "float", None, "constant smoothing length h [scene units]", nullable=True, gt=0.0
                        ),
                        "eta": Key("float", 1.2, "adaptive: h = eta (m/rho)^(1/d)", gt=0.0),
                        "tolerance": Key("float", 1.0e-4, "adaptive: relative h convergence", gt=0.0),
                        "max_iterations": Key(
                            "int",
                            50,
                            "adaptive: Newton iterations at most (each a neighbour pass; the kernel stops there)",
                            ge=1,
                            le=1000,
                        ),
                        "fast": Key(
                            "bool",
                            False,
                            "adaptive: a converged h keeps the rho and Omega of its own pass (no extra pass at the "
                            "new h, which differs by less than the tolerance); one neighbour pass fewer per "
                            "evaluation, results differ from false at the tolerance's level",
                        ),
                    }
                ),
                "viscosity": Section(
                    {
                        "alpha": Key(
                            "float",
                            1.0,
                            "Monaghan alpha_Pi, linear term (10); with a switch its maximum alpha_max",
                            ge=0.0,
                        ),
                        "beta": Key(
                            "float",
                            2.0,
                            "Monaghan beta_Pi, quadratic term (10) (signal_velocity form: "
                            "v_sig = c_i + c_j - beta w_ij); with a switch scaled by alpha_ij/alpha",
                            ge=0.0,
                        ),
                        "epsilon": Key("float", 0.1, "phi = eps h_ij in eq. (11)", gt=0.0),
                        "sound_speed": Key(
                            "choice",
                            "adiabatic",
                            "c in Pi: adiabatic sqrt(gamma(gamma-1)e), or the report's sqrt((gamma-1)e) (13)",
                            choices=("adiabatic", "report"),
                        ),
                        "form": Key(
                            "choice",
                            "monaghan",
                            "monaghan: eqs. (10)-(12); signal_velocity: Pi = -alpha v_sig w / (2 rhobar), "
                            "w = v_ij.r_hat, v_sig = c_i + c_j - beta w (Monaghan 1997, GADGET-2)",
                            choices=("monaghan", "signal_velocity"),
                        ),
                        "switch": Key(
                            "choice",
                            "none",
                            "per-particle time-dependent alpha: none, morris_monaghan (1997, "
                            "bounded source of Rosswog et al. 2000) or cullen_dehnen (2010)",
                            choices=("none", "morris_monaghan", "cullen_dehnen"),
                        ),
                        "alpha_min": Key("float", 0.1, "switch: the floor alpha decays to away from shocks", ge=0.0),
                        "decay": Key(
                            "float",
                            0.1,
                            "switch: decay rate, tau = h / (decay c) (Morris & Monaghan) or h / (decay v_sig) "
                            "(Cullen & Dehnen)",
                            gt=0.0,
                        ),
                        "balsara": Key(
                            "bool",
                            False,
                            "multiply Pi by the Balsara (1995) factor |div v| / (|div v| + |curl v| + 1e-4 c/h) "
                            "(identically 1 in 1-D)",
                        ),
                    }
                ),
                "conductivity": Section(
                    {
                        "alpha_u": Key(
                            "float",
                            1.0,
                            "alpha_u of de_i/dt += sum_j m_j alpha_u v_sig^u (e_i - e_j) F_ij / rhobar_ij (Price 2008)",
                            gt=0.0,
                        ),
                        "signal": Key(
                            "choice",
                            "pressure",
                            "v_sig^u: pressure sqrt(|p_i - p_j| / rhobar) (Price 2008), "
                            "or velocity |v_ij . r_hat| (Wadsley et al. 2008; for gravity)",
                            choices=("pressure", "velocity"),
                        ),
                    },
                    optional=True,
                    doc="artificial thermal conductivity (Price 2008); absent = none",
                ),
            }
        ),
        "integrator": Section(
            {
                "method": Key("choice", "leapfrog", "time integrator", choices=("leapfrog", "rk4", "rk45")),
                "dt": Key(
                    "float_or_adaptive",
                    "adaptive",
                    "fixed step, or 'adaptive' (CFL + force for leapfrog/rk4, error control for rk45)",
                    gt=0.0,
                ),
                "courant": Key("float", 0.3, "C_cour of the CFL limit", gt=0.0, le=1.0),
                "force_factor": Key("float", 0.25, "C_force of dt <= C sqrt(h/|a|)", gt=0.0, le=1.0),
                "rtol": Key("float", 1.0e-3, "rk45 relative tolerance (scipy's default)", gt=0.0),
                "atol": Key("float", 1.0e-6, "rk45 absolute tolerance (scipy's default)", gt=0.0),
                "allow_unstable_dt": Key("bool", False, "run a fixed dt above the CFL limit anyway"),
                "max_steps": Key(
                    "int",
                    10_000_000,
                    "stop with an error after this many steps (also refused before the run when the step limit "
                    "cannot reach t_end within them)",
                    ge=1,
                    le=10**12,
                ),
                "timesteps": Key(
                    "choice",
                    "global",
                    "global: one dt for all particles; individual: power-of-two time bins per particle (leapfrog; "
                    "docs/timesteps.md)",
                    choices=("global", "individual"),
                ),
                "time_bins": Key(
                    "int",
                    12,
                    "individual time steps: bins dt_block/2^k, k = 0 .. time_bins (the finest step is "
                    "dt_block/2^time_bins)",
                    ge=2,
                    le=24,
                ),
                "limiter": Key(
                    "bool",
                    True,
                    "individual time steps: the time-step limiter with wake-up (neighbours at most 2 bins apart); "
                    "false only to show what it prevents",
                ),
                "gravity_factor": Key(
                    "float",
                    0.25,
                    "individual time steps with gravity once per block: C_grav of the block limit T <= C_grav "
                    "sqrt(h_i/|g_i|) (larger: fewer gravity evaluations, larger errors; docs/timesteps.md)",
                    gt=0.0,
                    le=1.0,
                ),
                "hydro_kicks": Key(
                    "choice",
                    "particle",
                    "individual time steps: particle: each particle kicks with its own summed force on its own "
                    "steps (GADGET-2, SWIFT); pairwise: each pair's hydrodynamic impulse is shared, "
                    "equal and opposite, over the pair's own interval (momentum conserved to round-off, "
                    "angular momentum far better; 1.4-1.5x the cost of particle kicks) (docs/timesteps.md)",
                    choices=("particle", "pairwise"),
                ),
                "gravity_steps": Key(
                    "choice",
                    "block",
                    "individual time steps with self-gravity: block: gravity for all particles once per block, "
                    "held through the block on each particle's own kicks (its momentum exchanged exactly); "
                    "split (with hydro_kicks: pairwise): once per block, given as two half kicks at the block's "
                    "ends with the hydrodynamics on the bins in between (multiple time stepping: "
                    "its angular momentum exchanged exactly too, the balance of pressure and gravity less well "
                    "kept); particle: for the active particles at every substep (docs/timesteps.md)",
                    choices=("block", "split", "particle"),
                ),
            }
        ),
        "time": Section(
            {
                "t_end": Key("float", REQUIRED, "end time [scene units]", gt=0.0),
                "output_interval": Key("float", REQUIRED, "time between frames/snapshots", gt=0.0),
            }
        ),
        "output": Section(
            {
                "vtk": Key("bool", True, "write VTK frames (frames.pvd + frames/*.vtp)"),
                "snapshots": Key("bool", True, "write HDF5 snapshots (snapshots/*.hdf5)"),
            }
        ),
        "checkpoints": Section(
            {
                "interval": Key(
                    "float",
                    None,
                    "simulated time between checkpoints (none: only the wall-clock interval)",
                    nullable=True,
                    gt=0.0,
                ),
                "wall_interval": Key(
                    "float", 600.0, "wall-clock seconds between checkpoints (null: none)", nullable=True, gt=0.0
                ),
                "keep": Key("int", 2, "checkpoints kept (older ones are pruned)", ge=1),
            }
        ),
        "gravity": Section(
            {
                "G": Key("float", 6.674e-11, "gravitational constant [scene units]", gt=0.0),
                "method": Key(
                    "choice",
                    "direct",
                    "direct: O(N^2) sum (exact, the reference); tree: Barnes-Hut radix tree with quadrupoles, "
                    "softened pairs exact; auto: tree from 1000 particles on (above the measured CPU break-even, "
                    "about 600), direct below. Default direct: exact, momentum to round-off",
                    choices=("auto", "direct", "tree"),
                ),
                "opening_angle": Key(
                    "float",
                    0.5,
                    "tree: opening angle theta, a node is used whole beyond b_max/theta of its centre of mass "
                    "(median force error 5e-4 at 0.5, 2e-3 at 0.7)",
                    gt=0.0,
                    le=1.0,
                ),
                "leaf_size": Key(
                    "int",
                    8,
                    "tree: nodes of at most this many particles are summed particle by particle when opened",
                    ge=1,
                ),
                "group_size": Key(
                    "int",
                    16,
                    "tree: particles per shared walk (tree nodes of at most this many); "
                    "1 = a walk per particle (most parallel, for GPUs)",
                    ge=1,
                    le=1024,
                ),
                "softening": Key(
                    "float_or_adaptive",
                    "adaptive",
                    "adaptive: each pair softened by the particles' smoothing lengths h_i, h_j (15)-(16), with the "
                    "Price & Monaghan (2007) correction under adaptive h; or a fixed Plummer-equivalent softening "
                    "epsilon [scene units, m for SI scenes]: every pair softened by the same cubic spline of "
                    "h = 1.4 epsilon (support 2.8 epsilon, potential -G m/epsilon at r = 0: GADGET-2's and SWIFT's "
                    "convention), Newtonian beyond 2.8 epsilon (docs/physics.md)",
                    gt=0.0,
                ),
            },
            optional=True,
            doc="self-gravity with cubic-spline softening (15)-(16); absent = no gravity",
        ),
        "point_mass": Section(
            {
                "mass": Key("float", REQUIRED, "mass M of the point [scene units, kg for SI scenes]", gt=0.0),
                "position": Key("list", [0.0, 0.0, 0.0], "its fixed position r0, three numbers [scene units]"),
                "softening": Key(
                    "float",
                    0.0,
                    "Plummer softening epsilon [scene units]: phi = -G M / sqrt(|r - r0|^2 + epsilon^2) (SWIFT's "
                    "point_mass_softened); 0: Newtonian (SWIFT's point_mass; a particle that reaches r0 stops the run)",
                    ge=0.0,
                ),
                "G": Key("float", 6.674e-11, "gravitational constant [scene units]", gt=0.0),
            },
            optional=True,
            doc="an external point mass fixed at r0, eqs. (17)-(18) (terms/point_mass.py); absent = none",
        ),
        "verification": Section(
            {
                "exact": Key(
                    "choice",
                    "riemann",
                    "reference to compare with: riemann (tubes, at t_end), sedov (sedov_blast, at t_end), "
                    "spherical_collapse (evrard_sphere: the 1-D Lagrangian solution, energies at every output)",
                    choices=("riemann", "sedov", "spherical_collapse"),
                ),
                "window": Key(
                    "pair", [-0.4, 0.4], "riemann: x window of the L1 errors; sedov: radii [r_lo, r_hi] in shock radii"
                ),
                "shells": Key("int", 2000, "spherical_collapse: shells of the 1-D reference", ge=10),
            },
            optional=True,
        ),
        "render": Section(
            {
                "movie": Key("bool", True, "make a movie at the end of the run"),
                "stills": Key("bool", True, "make stills"),
                "color_by": Key(
                    "choice", "density", "colour quantity", choices=("density", "internal_energy", "pressure", "body")
                ),
                "size": Key("str", "1280x720", "image size WIDTHxHEIGHT [pixels], each 16 to 8192"),
                "fps": Key("int", 24, "frames per second", ge=1),
            },
            optional=True,
        ),
    }
)


# --------------------------------------------------------------------------- validation


def _fail(path: str, message: str) -> None:
    raise SceneError(f"{path}: {message}")


# YAML 1.1 (PyYAML) reads 1.7507e27 (no exponent sign, or no dot) as a string: accept that form.
_SCIENTIFIC = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")


def _check_number(path: str, key: Key, value: Any) -> float:
    if isinstance(value, str) and _SCIENTIFIC.match(value.strip()):
        value = float(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(path, f"expected a number, got {short(value)}")
    try:
        value = float(value)
    except OverflowError:  # an integer beyond the largest float
        _fail(path, f"expected a finite number, got an integer of {len(str(abs(value)))} digits")
    if not math.isfinite(value):
        _fail(path, f"expected a finite number, got {value!r}")
    if key.gt is not None and not value > key.gt:
        _fail(path, f"must be > {key.gt:g}, got {value:g}")
    if key.ge is not None and not value >= key.ge:
        _fail(path, f"must be >= {key.ge:g}, got {value:g}")
    if key.le is not None and not value <= key.le:
        _fail(path, f"must be <= {key.le:g}, got {value:g}")
    return value


#: Longest text value [characters]: names and paths; the free-text description may be longer.
_MAX_TEXT = 256
_MAX_DESCRIPTION = 4096


def _check_text(path: str, value: str) -> None:
    """Names, devices and paths: printable characters only (no NUL, newline or escape codes)."""
    free_text = path == "scene.description"
    limit = _MAX_DESCRIPTION if free_text else _MAX_TEXT
    if len(value) > limit:
        _fail(path, f"at most {limit} characters, got {len(value)}")
    bad = [ch for ch in value if not (ch.isprintable() or (free_text and ch in "\n\t"))]
    if bad:
        _fail(path, f"printable characters only, got {short(bad[0])} in {short(value)}")


_IMAGE_SIZE = re.compile(r"^(\d{1,5})x(\d{1,5})$")


def _check_image_size(path: str, text: str) -> None:
    """render.size: WIDTHxHEIGHT, each 16 to 8192 pixels (the renderer's limits)."""
    match = _IMAGE_SIZE.match(text.strip().lower())
    if match is None or not all(16 <= int(v) <= 8192 for v in match.groups()):
        _fail(path, f"expected WIDTHxHEIGHT in pixels, each 16 to 8192 (e.g. 1280x720), got {short(text)}")


def _check_value(path: str, key: Key, value: Any) -> Any:
    if value is None:
        if key.nullable:
            return None
        _fail(path, f"a value is required ({key.doc})")
    kind = key.kind
    if kind == "float":
        return _check_number(path, key, value)
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                _fail(path, f"expected an integer, got {short(value)}")
        _check_number(path, key, value)
        return int(value)
    if kind == "bool":
        if not isinstance(value, bool):
            _fail(path, f"expected true or false, got {short(value)}")
        return value
    if kind == "str":
        if not isinstance(value, str):
            _fail(path, f"expected a string, got {short(value)}")
        _check_text(path, value)
        return value
    if kind == "choice":
        if value not in key.choices:
            _fail(path, f"expected one of {', '.join(key.choices)}, got {short(value)}")
        return value
    if kind == "float_or_adaptive":
        if value == "adaptive":
            return value
        written_as_number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if not written_as_number and not (isinstance(value, str) and _SCIENTIFIC.match(value.strip())):
            _fail(path, f"expected 'adaptive' or a number, got {short(value)}")
        return _check_number(path, key, value)
    if kind == "pair":
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            _fail(path, f"expected a list of two numbers, got {short(value)}")
        plain = Key("float", None, key.doc)
        a, b = (_check_number(f"{path}[{k}]", plain, v) for k, v in enumerate(value))
        if not a < b:
            _fail(path, f"expected [low, high] with low < high, got {short(value)}")
        return [a, b]
    if kind == "list":
        if not isinstance(value, list):
            _fail(path, f"expected a list, got {short(value)}")
        return value
    raise AssertionError(kind)


def _unknown(path: str, name: str, allowed) -> None:
    allowed = sorted(allowed)
    near = difflib.get_close_matches(str(name)[:200], allowed, n=1)
    hint = f" (did you mean '{near[0]}'?)" if near else ""
    shown = str(name) if isinstance(name, str) and name.isprintable() and len(name) <= 40 else short(name, 40)
    where = f"{path}.{shown}" if path else shown
    _fail(where, f"unknown key{hint}; allowed: {', '.join(allowed)}")


def _resolve(path: str, spec, value: Any) -> Any:
    if isinstance(spec, Key):
        if value is REQUIRED:
            _fail(path, f"missing required key ({spec.doc})")
        return _check_value(path, spec, copy.deepcopy(value))
    if isinstance(spec, Union):
        value = {} if value is None else value
        if not isinstance(value, dict):
            _fail(path, f"expected a section (mapping), got {short(value)}")
        kind = value.get("kind", spec.default_kind)
        if not isinstance(kind, str) or kind not in spec.variants:
            _fail(f"{path}.kind", f"expected one of {', '.join(spec.variants)}, got {short(kind)}")
        rest = {k: v for k, v in value.items() if k != "kind"}
        resolved = _resolve(path, spec.variants[kind], rest)
        return {"kind": kind, **resolved}
    # Section
    if value is None:
        value = {}
    if not isinstance(value, dict):
        _fail(path or "scene", f"expected a section (mapping), got {short(value)}")
    for name in value:
        if name not in spec.keys:
            _unknown(path, name, spec.keys)
    out = {}
    for name, sub in spec.keys.items():
        sub_path = f"{path}.{name}" if path else name
        if isinstance(sub, Section) and sub.optional and value.get(name) is None:
            out[name] = None  # absent, or written as null (as in a resolved scene): switched off
            continue
        default = sub.default if isinstance(sub, Key) else None
        out[name] = _resolve(sub_path, sub, value.get(name, default))
    return out


# --------------------------------------------------------------------------- cross-key checks


def _check_scene(data: dict) -> None:
    """Checks that involve several keys or the physics of the state."""
    init = data["initial"]
    smoothing = data["hydro"]["smoothing"]
    if smoothing["mode"] is None:
        smoothing["mode"] = "constant" if init["kind"] == "riemann_tube" else "adaptive"
    if data["time"]["output_interval"] > data["time"]["t_end"]:
        _fail("time.output_interval", f"must be <= time.t_end ({data['time']['t_end']:g})")
    if init["kind"] == "riemann_tube":
        lo, hi = init["x_range"]
        if not lo < init["interface"] < hi:
            _fail("initial.interface", f"must lie inside initial.x_range ({lo:g}, {hi:g}), got {init['interface']:g}")
        if smoothing["mode"] == "constant" and smoothing["length"] is None:
            _fail("hydro.smoothing.length", "required when hydro.smoothing.mode is constant (a length > 0)")
        if data["gravity"] is not None:
            _fail("gravity", "self-gravity is for 3-D planet scenes, not for initial.kind riemann_tube")
        layout = (init["x_range"], init["interface"], init["left"]["density"], init["right"]["density"])
        if not math.isfinite(sum(tube_masses(*layout))):
            _fail(
                "initial.left.density", f"the tube's mass (density x length) overflows: {short(tube_masses(*layout))}"
            )
        n_left, n_right = tube_counts(*layout, init["particles"])
        if n_left < 2 or n_right < 2:
            _fail(
                "initial.particles", f"too few to resolve both sides (left {n_left}, right {n_right}); use at least 10"
            )
    hydro = data["hydro"]
    visc = hydro["viscosity"]
    if hydro["kernel"] != "cubic_spline" and data["gravity"] is not None:
        _fail(
            "hydro.kernel",
            f"{hydro['kernel']} is for scenes without gravity (the softened gravity, eqs. 15-16, "
            "and its correction use the cubic spline); use cubic_spline",
        )
    if visc["switch"] != "none" and not visc["alpha_min"] < visc["alpha"]:
        _fail(
            "hydro.viscosity.alpha_min",
            f"must be < hydro.viscosity.alpha ({visc['alpha']:g}, the switch's alpha_max), got {visc['alpha_min']:g}",
        )
    if init["kind"] == "riemann_tube" and init["boundary"] == "periodic" and smoothing["mode"] == "constant":
        factor = support_radius_factor(hydro["kernel"])
        lo, hi = init["x_range"]
        if not factor * smoothing["length"] < hi - lo:
            _fail(
                "hydro.smoothing.length",
                f"the support {factor:g}h must be shorter than half the periodic box ({hi - lo:g}), "
                f"got h = {smoothing['length']:g}",
            )
    integ = data["integrator"]
    if integ["method"] == "rk45" and integ["dt"] != "adaptive":
        _fail(
            "integrator.dt",
            "rk45 chooses its own step by error control (set rtol/atol); a fixed dt needs leapfrog or rk4",
        )
    if integ["timesteps"] == "global" and not integ["limiter"]:
        _fail(
            "integrator.limiter",
            "the time-step limiter acts on individual time steps only (integrator.timesteps: individual)",
        )
    if integ["hydro_kicks"] == "pairwise" and integ["timesteps"] == "global":
        _fail(
            "integrator.hydro_kicks",
            "hydro_kicks acts on individual time steps (integrator.timesteps: individual); "
            "a global step kicks every pair at once",
        )
    if integ["hydro_kicks"] == "pairwise" and integ["gravity_steps"] == "particle" and data["gravity"] is not None:
        _fail(
            "integrator.hydro_kicks",
            "pairwise kicks take gravity once per block (gravity_steps: block or split); "
            "gravity for the active particles at every substep goes with hydro_kicks: particle",
        )
    if integ["gravity_steps"] in ("particle", "split") and (integ["timesteps"] == "global" or data["gravity"] is None):
        _fail(
            "integrator.gravity_steps",
            "gravity_steps acts on individual time steps (integrator.timesteps: individual) "
            "of a scene with a gravity section",
        )
    if integ["gravity_steps"] == "split" and integ["hydro_kicks"] != "pairwise":
        _fail(
            "integrator.gravity_steps",
            "split gravity goes with integrator.hydro_kicks: pairwise (with each particle's own kicks it keeps no "
            "angular momentum and loses the balance: use gravity_steps: block)",
        )
    if integ["timesteps"] == "individual":
        if integ["method"] != "leapfrog":
            _fail(
                "integrator.timesteps",
                f"individual time steps need method leapfrog (kick-drift-kick per time bin), got {integ['method']}",
            )
        if integ["dt"] != "adaptive":
            _fail(
                "integrator.timesteps",
                "individual time steps choose each particle's step from its own limit; "
                "remove integrator.dt or use timesteps: global",
            )
    if data["render"] is not None:
        _check_image_size("render.size", data["render"]["size"])
    if data["verification"] is not None:
        applies = VerificationParams.APPLIES_TO[data["verification"]["exact"]]
        if init["kind"] not in applies:
            _fail(
                "verification.exact",
                f"{data['verification']['exact']} applies to initial.kind {' or '.join(applies)} only, "
                f"got {init['kind']}",
            )
    if init["kind"] == "sod_box":
        lo, hi = init["x_range"]
        if not lo < init["interface"] < hi:
            _fail("initial.interface", f"must lie inside initial.x_range ({lo:g}, {hi:g}), got {init['interface']:g}")
        multiple = 2.0 * (hi - lo) / init["cross_section"]
        if abs(multiple - round(multiple)) > 1e-9 * multiple:
            _fail(
                "initial.cross_section",
                f"the box length along x, 2 (x_hi - x_lo) = {2.0 * (hi - lo):g}, "
                "must be a whole multiple of it (the neighbour grid wraps with the box), "
                f"got {init['cross_section']:g}",
            )
        if data["gravity"] is not None:
            _fail("gravity", "self-gravity is not available in a periodic box (initial.kind sod_box)")
    point_mass = data["point_mass"]
    if point_mass is not None:
        vec = point_mass["position"]
        if len(vec) != 3:
            _fail("point_mass.position", f"expected three numbers, got {short(vec)}")
        plain = Key("float", 0.0, "")
        point_mass["position"] = [_check_number(f"point_mass.position[{i}]", plain, v) for i, v in enumerate(vec)]
        if init["kind"] in ("riemann_tube", "sod_box"):
            _fail("point_mass", f"an external point mass is for open 3-D scenes, not for initial.kind {init['kind']}")
        if data["integrator"]["hydro_kicks"] == "pairwise":
            _fail(
                "integrator.hydro_kicks",
                "pairwise kicks take F as the pairs' forces alone; with point_mass use hydro_kicks: particle",
            )
    if init["kind"] in ("sedov_blast", "evrard_sphere", "sod_box") and smoothing["mode"] != "adaptive":
        _fail("hydro.smoothing.mode", f"initial.kind {init['kind']} needs adaptive h (its density spans decades)")
    if init["kind"] == "evrard_sphere" and data["gravity"] is None:
        _fail("gravity", "initial.kind evrard_sphere needs a gravity section")
    if init["kind"] == "planets":
        bodies = init["bodies"]
        if not 1 <= len(bodies) <= 2:
            _fail("initial.bodies", f"expected one or two bodies, got {len(bodies)}")
        resolved = []
        for k, body in enumerate(bodies):
            body = _resolve(f"initial.bodies[{k}]", PLANET_BODY, body)
            for name in ("position", "velocity", "spin"):
                vec = body[name]
                if len(vec) != 3:
                    _fail(f"initial.bodies[{k}].{name}", f"expected three numbers, got {short(vec)}")
                body[name] = [
                    _check_number(f"initial.bodies[{k}].{name}[{i}]", Key("float", 0.0, ""), v)
                    for i, v in enumerate(vec)
                ]
            if body["source"] != "polytrope" and not body["file"]:
                _fail(f"initial.bodies[{k}].file", f"required for source {body['source']}")
            n_poly = body["polytropic_index"]
            if n_poly is not None and not n_poly < 5.0:
                _fail(
                    f"initial.bodies[{k}].polytropic_index",
                    f"must be < 5 (n >= 5 has no finite surface), got {n_poly:g}",
                )
            resolved.append(body)
        init["bodies"] = resolved
        relax = init["relax"]
        if relax["max_dynamical_times"] < relax["dynamical_times"]:
            _fail(
                "initial.relax.max_dynamical_times",
                f"must be >= initial.relax.dynamical_times ({relax['dynamical_times']:g}), "
                f"got {relax['max_dynamical_times']:g}",
            )
        if len(bodies) == 2 and init["separation"] is None:
            _fail("initial.separation", "required for two bodies (centre distance, > 0)")
        if len(bodies) == 2 and not init["impact_parameter"] < init["separation"]:
            _fail(
                "initial.impact_parameter",
                f"must be < initial.separation ({init['separation']:g}), got {init['impact_parameter']:g}",
            )
        if smoothing["mode"] == "constant" and smoothing["length"] is None:
            _fail("hydro.smoothing.length", "required when hydro.smoothing.mode is constant (a length > 0, in m)")
        if data["gravity"] is None:
            _fail("gravity", "planet scenes need a gravity section")
        if data["units"]["system"] != "SI":
            _fail("units.system", "planet scenes are written in SI units (set units.system: SI)")


def tube_masses(x_range, interface: float, left_density: float, right_density: float) -> tuple[float, float]:
    """Mass left and right of the interface: density x length on each side (scene units)."""
    lo, hi = x_range
    return left_density * (interface - lo), right_density * (hi - interface)


def tube_counts(x_range, interface: float, left_density: float, right_density: float, n: int) -> tuple[int, int]:
    """Particle counts left and right of the interface for equal masses (m = total mass / N)."""
    mass_left, mass_right = tube_masses(x_range, interface, left_density, right_density)
    n_left = int(round(n * (mass_left / (mass_left + mass_right))))
    return n_left, n - n_left


# --------------------------------------------------------------------------- public API


@dataclass(frozen=True)
class Scene:
    """A validated scene: ``data`` is the full, defaults-filled nested dict; ``path`` its file."""

    data: dict
    path: Path | None = None
    overrides: tuple = field(default=())

    def __getitem__(self, section: str):
        return self.data[section]

    def get(self, dotted: str):
        node = self.data
        for part in dotted.split("."):
            node = node[part]
        return node

    @property
    def base_dir(self) -> Path:
        """Folder that relative file paths in the scene are resolved against."""
        return self.path.parent if self.path is not None else Path.cwd()

    @property
    def dimension(self) -> int:
        return INITIAL_PARAMS[self.data["initial"]["kind"]].dimension

    def with_overrides(self, overrides: dict[str, Any]) -> "Scene":
        """A new scene with dotted-key overrides applied and validated again."""
        raw = copy.deepcopy(self.data)
        for name, sub in SCHEMA.keys.items():  # absent optional sections (None) stay absent
            if isinstance(sub, Section) and sub.optional and raw.get(name) is None:
                raw.pop(name, None)
        _apply_overrides(raw, overrides)
        return Scene(resolve(raw), self.path, self.overrides + tuple(overrides.items()))

    def to_yaml(self) -> str:
        header = f"# resolved scene '{self.data['scene']['name']}' (every key, defaults filled)\n"
        return header + dumps(self.data, sort_keys=False)


def resolve(raw: Any) -> dict:
    """Validate a raw scene mapping and fill defaults. Raises SceneError."""
    if not isinstance(raw, dict):
        raise SceneError(f"scene: expected a mapping of sections at the top level, got {type(raw).__name__}")
    data = _resolve("", SCHEMA, raw)
    _check_scene(data)
    return data


def _apply_overrides(raw: dict, overrides: dict[str, Any]) -> None:
    for dotted, value in overrides.items():
        parts = dotted.split(".")
        if not all(parts):
            raise SceneError(f"--set {dotted}: expected section.key=value")
        node = raw
        for part in parts[:-1]:
            if not isinstance(node.get(part), dict):
                node[part] = {} if node.get(part) is None else node[part]
            if not isinstance(node[part], dict):
                raise SceneError(f"{dotted}: '{part}' is a value, not a section")
            node = node[part]
        node[parts[-1]] = value


def parse_override(text: str) -> tuple[str, Any]:
    """'section.key=value' -> (dotted key, YAML-parsed value)."""
    if "=" not in text:
        raise SceneError(f"--set {text}: expected section.key=value")
    key, value = text.split("=", 1)
    key = key.strip()
    shown = key if key.isprintable() and len(key) <= 80 else short(key, 80)
    try:
        parsed = loads(value, "value") if value.strip() else None
    except SceneError as exc:
        raise SceneError(f"--set {shown}: the value is not valid YAML ({str(exc).removeprefix('value: ')})") from None
    return key, parsed


def load_scene(path: str | Path, overrides: dict[str, Any] | None = None) -> Scene:
    """Read, validate and resolve a scene file (YAML, safe loader). Raises SceneError."""
    path = Path(path)
    raw = load_file(path, "scene file")
    if raw is None:
        raise SceneError(f"{path}: the scene file is empty")
    if not isinstance(raw, dict):
        raise SceneError(f"{path}: expected a mapping of sections at the top level")
    if overrides:
        _apply_overrides(raw, overrides)
    try:
        data = resolve(raw)
    except SceneError as exc:
        raise SceneError(f"{path}: {exc}") from None
    return Scene(data, path.resolve(), tuple((overrides or {}).items()))
