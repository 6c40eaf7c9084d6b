"""Pair kernels of the hydrodynamics, generated for one scheme (warpsph.config.scheme.HydroScheme).

Files by term: density.py (summation density, the adaptive-h solve), forces.py (pressure force,
de/dt, the switch's div v and v_signal), viscosity.py (Pi_ij), conductivity.py (Price 2008),
gradients.py (Balsara factor, Cullen & Dehnen limiter), limiter.py, pair_kicks.py and
reach_marks.py (individual time steps). Each pass is init / pair / end (a PairPass); pass_kernel.py generates the kernel
around it (thread -> particle, the active check, the first query) and neighbour_loop.py is the
one traversal they all use; structs.py holds the arrays they read.

Each kernel is made by a factory ``*_kernel(scheme, scalar)``: the scheme's options are constants
of the generated code (``wp.static``), so an option costs nothing where it is off and a scheme
compiles only the code it runs. Each kernel is its own Warp module (``module="unique"``), named
by a hash of its code and constants: a scheme's kernels compile once and load from Warp's kernel
cache on later runs; factories are cached per (scheme, precision) within a process.
"""

from .density import density_adaptive_h_kernel, density_context, density_fixed_h_kernel
from .forces import force_context, forces_kernel
from .gradients import gradient_context, velocity_gradients_kernel
from .reach_marks import reach_marks_context, reach_marks_kernel
from .structs import fill, neighbours, particles

__all__ = [
    "density_adaptive_h_kernel",
    "density_context",
    "density_fixed_h_kernel",
    "fill",
    "force_context",
    "forces_kernel",
    "gradient_context",
    "neighbours",
    "particles",
    "reach_marks_context",
    "reach_marks_kernel",
    "velocity_gradients_kernel",
]
