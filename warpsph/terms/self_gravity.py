"""Self-gravity term: softened gravity (15)-(16) by direct summation or a Barnes-Hut tree.

Imported only by scenes with a ``gravity`` section, so scenes without one never compile it.

``gravity.method`` (scene key; default ``direct``):

* ``direct`` -- the O(N^2) gather sum of kernels/gravity.py: exact, the reference.
* ``tree``   -- a binary radix (Karras) tree over Morton-sorted particles, rebuilt on the device at
  every evaluation, walked per particle with the opening angle ``gravity.opening_angle`` (theta)
  and quadrupoles (kernels/tree.py). Pairs closer than 2 max(h_i, h_j) are always exact.
* ``auto``   -- tree from TREE_ABOVE particles on, direct below (the measured break-even).

What the tree gives up: its forces are not antisymmetric pair by pair (a node acts on a particle,
the particle does not act back on the node), so total momentum and angular momentum are no
longer conserved to round-off. Measured (tests/test_tree_gravity.py): |sum m a| / sum m |a| =
2e-6 .. 4e-4 per evaluation (about 3e-4 theta^2); a 1000-particle planet over 3 t_dyn at
theta 0.5 drifts by dP = 1.2e-4 M v_esc and dL = 3.5e-5 M R v_esc (direct: 5e-18), while the
energy error stays at the direct sum's level (7e-6 of |E_grav|). Runs that need the momenta to
round-off (the 1e-10 acceptance targets) need ``method: direct``.

Everything inside :meth:`SelfGravity.accumulate` is a device launch on buffers allocated here
(the radix sort included), so it is captured into the step graphs like the rest of the step.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from warpsph.config.gravity_method import TREE_ABOVE, resolve_method  # noqa: F401 (TREE_ABOVE: re-exported)
from warpsph.kernels import gravity as gk
from warpsph.model.fields import Field
from warpsph.terms.base import Term

#: Chunk length of the bounding-box reduction (as in reduction.py).
_CHUNK = 1024

#: ``gravity.softening: <epsilon>``: the cubic spline's h per Plummer-equivalent epsilon. The
#: spline's support 2h = 2.8 epsilon (GADGET-2's h_GADGET = 2.8 epsilon; SWIFT's
#: kernel_gravity_softening_plummer_equivalent with its GADGET-2 spline), so that the potential
#: at r = 0, -1.4 G m/h, is the Plummer sphere's -G m/epsilon (docs/physics.md).
SPLINE_H_PER_EPSILON = 1.4


class GravityTree:
    """Device buffers and launches of the tree build (allocated once for N particles)."""

    def __init__(
        self, state, opening_angle: float, leaf_size: int, group_size: int, launcher, correction: bool, softening=None
    ):
        """``correction``: the walk adds the adaptive-softening correction (kernels/tree.py's
        kernels are generated with or without it); ``softening``: the fixed spline softening
        length h (internal units) of every pair, or None for h_i, h_j."""
        from warpsph.kernels import tree

        self.launcher = launcher
        self.fixed = softening is not None
        self.softening = state.scalar(softening if self.fixed else 0.0)
        self.tk = tree.tree_kernels(correction, state.scalar, self.fixed)
        self.state = state
        self.device = state.device
        n = self.n = state.count
        s = state.scalar
        self.inv_theta2 = s(1.0 / (opening_angle * opening_angle))
        self.leaf_size = int(leaf_size)
        self.group_size = int(group_size)
        self.chunk = _CHUNK if n > _CHUNK else max(1, n)
        self.n_chunks = (n + self.chunk - 1) // self.chunk
        dev = self.device
        self.partial = wp.zeros((self.n_chunks, 6), dtype=s, device=dev)
        self.box = wp.zeros(6, dtype=s, device=dev)
        # radix_sort_pairs sorts in place and needs room for 2 n keys and values
        self.keys = wp.zeros(2 * n, dtype=wp.int64, device=dev)
        self.order = wp.zeros(2 * n, dtype=wp.int32, device=dev)  # order[k]: particle at sorted k
        self.points = wp.zeros(n, dtype=state.vector, device=dev)
        self.mass = state.zeros()
        self.h = state.zeros()
        self.zeta_over_omega = state.zeros()
        m = max(n - 1, 1)  # internal nodes
        self.first = wp.zeros(m, dtype=wp.int32, device=dev)
        self.last = wp.zeros(m, dtype=wp.int32, device=dev)
        self.left = wp.zeros(m, dtype=wp.int32, device=dev)
        self.right = wp.zeros(m, dtype=wp.int32, device=dev)
        self.right_of_split = wp.zeros(m, dtype=wp.int32, device=dev)
        self.node = wp.zeros((m, tree.NODE_COLUMNS), dtype=s, device=dev)
        self.group_node = wp.zeros(n, dtype=wp.int32, device=dev)
        self.acc = wp.zeros(n, dtype=state.vector, device=dev)  # walk scratch (sorted order)
        self.pot = state.zeros()

    def build(self, points, mass, h) -> None:
        """Sort by Morton key, build the radix tree, compute the node moments (device only)."""
        tk, dev, n = self.tk, self.device, self.n
        wp.launch(tk.bbox_chunks, dim=self.n_chunks, inputs=[points, n, self.chunk, self.partial], device=dev)
        wp.launch(tk.bbox_final, dim=1, inputs=[self.partial, self.n_chunks, self.box], device=dev)
        wp.launch(tk.morton_codes, dim=n, inputs=[points, self.box, self.keys, self.order], device=dev)
        wp.utils.radix_sort_pairs(self.keys, self.order, n)
        wp.launch(
            tk.gather_sorted,
            dim=n,
            inputs=[self.order, points, mass, h, self.softening],
            outputs=[self.points, self.mass, self.h],
            device=dev,
        )
        wp.launch(tk.clear_groups, dim=n, inputs=[n], outputs=[self.group_node], device=dev)
        if n > 1:
            wp.launch(
                tk.radix_tree,
                dim=n - 1,
                inputs=[self.keys, n],
                outputs=[self.first, self.last, self.left, self.right, self.right_of_split],
                device=dev,
            )
            # each node gathers its own range (O(N depth) in all): split over the threads
            self.launcher.split(
                "node_moments",
                lambda part, parts, dim: wp.launch(
                    tk.node_moments,
                    dim=dim,
                    inputs=[part, parts, n - 1, self.points, self.mass, self.h, self.first, self.last, self.inv_theta2],
                    outputs=[self.node],
                    device=dev,
                ),
                count=n - 1,
            )
            wp.launch(
                tk.mark_groups,
                dim=n - 1,
                inputs=[self.first, self.last, self.left, self.right, n, self.group_size],
                outputs=[self.group_node],
                device=dev,
            )

    def use_correction(self, on: bool) -> None:
        """Walk with (or without) the adaptive-softening correction from now on."""
        from warpsph.kernels import tree

        self.tk = tree.tree_kernels(on, self.state.scalar, self.fixed)

    def _tree_args(self):
        return [self.first, self.last, self.left, self.right_of_split, self.node, self.n, self.leaf_size]

    def sort_zeta(self, zeta, omega) -> None:
        """zeta/Omega in the tree's (sorted) order, for the correction terms of the walk."""
        wp.launch(
            self.tk.sorted_zeta_over_omega,
            dim=self.n,
            inputs=[self.order, zeta, omega],
            outputs=[self.zeta_over_omega],
            device=self.device,
        )

    def gravity(self, G, active, F, potential) -> None:
        """Walk the groups with an active member (state.active) and add their members' gravity to F."""
        tk, n = self.tk, self.n
        self.launcher.split(
            "tree_gravity",
            lambda part, parts, dim: wp.launch(
                tk.tree_gravity,
                dim=dim,
                inputs=[
                    part,
                    parts,
                    n,
                    self.points,
                    self.mass,
                    self.h,
                    self.zeta_over_omega,
                    self.order,
                    self.group_node,
                    *self._tree_args(),
                    G,
                    active,
                ],
                outputs=[self.acc, self.pot, F, potential],
                device=self.device,
            ),
        )


class SelfGravity(Term):
    """Adds (15)-(16) to F; with adaptive h also the Price & Monaghan (2007) correction.

    A term of the force model (terms/base.py), registered lazily (terms/registry.py): wanted
    where the scene has a ``gravity`` section; it owns ``zeta`` where the softening is adaptive."""

    name = "gravity"
    long_range = True  # individual time steps may evaluate it once per block

    @classmethod
    def wanted(cls, params, scheme) -> bool:
        return params.gravity is not None

    @classmethod
    def fields(cls, params, scheme) -> list:
        """Adaptive softening: zeta_i, summed by the density pass (its pairs are the density's)."""
        return [Field("zeta", checkpoint="Zeta" if scheme.individual else None)] if scheme.zeta else []

    @classmethod
    def build(cls, setup) -> SelfGravity:
        """The run's self-gravity: G of the initial conditions' units (``internal``) or the scene's;
        gravity.softening in internal units (``internal["length"]``: the internal unit of length
        in scene units)."""
        G = setup.internal.get("G", setup.params.gravity.G)
        adaptive = setup.scheme.adaptive_h
        epsilon = setup.params.gravity.softening
        epsilon = None if epsilon == "adaptive" else epsilon / setup.internal.get("length", 1.0)
        return cls(
            G,
            setup.state,
            setup.grid,
            adaptive_h=adaptive,
            config=setup.params.gravity,
            launcher=setup.launcher,
            zeta_from_density=adaptive,
            zeta=setup.fields.get("zeta"),
            softening=epsilon,
        )

    def __init__(
        self,
        G: float,
        state,
        grid,
        adaptive_h: bool,
        config,
        launcher=None,
        zeta_from_density: bool = False,
        zeta=None,
        softening: float | None = None,
    ):
        """G in internal units (1 for planet scenes, see units.py); ``config`` is the run's
        gravity parameters (params.GravityParams: method, opening_angle, leaf_size, group_size);
        ``launcher`` splits the pair loops over host threads (parallel.py; default: a new one).
        ``zeta_from_density``: the density pass fills ``self.zeta`` (force_model.ForceModel does, from
        the same pairs); otherwise accumulate() computes it with a pass over the hash grid. ``zeta``:
        the array it goes into (the run's field; default: one of its own). ``softening``:
        gravity.softening's Plummer-equivalent epsilon in internal units, or None (``adaptive``:
        the pairs are softened by h_i, h_j)."""
        from warpsph.model.parallel import Launcher

        self.launcher = launcher if launcher is not None else Launcher(state.device, state.count)
        self.state = state
        self.grid = grid
        self.G = state.scalar(G)
        # a fixed softening: every pair's spline softening length (h_i, h_j: 0, unused)
        self.fixed_softening = softening is not None
        spline_h = SPLINE_H_PER_EPSILON * float(softening) if self.fixed_softening else None
        self.softening = state.scalar(spline_h if self.fixed_softening else 0.0)
        self._correction = bool(adaptive_h) and not self.fixed_softening
        self.zeta = state.zeros() if zeta is None else zeta
        self.zeta_from_density = bool(zeta_from_density)
        self.potential = state.zeros()
        self.method = resolve_method(config.method, state.count)
        self.opening_angle = float(config.opening_angle)
        self.leaf_size = int(config.leaf_size)
        self.group_size = int(config.group_size)
        self.direct = None  # the direct-sum kernel, with or without the correction
        if self.method == "direct":
            self.direct = gk.direct_gravity_kernel(self._correction, state.scalar, self.fixed_softening)
        self.tree = None
        if self.method == "tree":
            self.tree = GravityTree(
                state, self.opening_angle, self.leaf_size, self.group_size, self.launcher, self._correction, spline_h
            )

    @property
    def correction(self) -> bool:
        """Whether the Price & Monaghan (2007) adaptive-softening correction is added (adaptive h and
        softening)."""
        return self._correction

    @correction.setter
    def correction(self, on: bool) -> None:
        """Switching it selects the kernels generated for the new value (a test compares both)."""
        self._correction = bool(on)
        if self.direct is not None:
            self.direct = gk.direct_gravity_kernel(self._correction, self.state.scalar, self.fixed_softening)
        if self.tree is not None:
            self.tree.use_correction(self._correction)

    def accumulate(self, F: wp.array) -> None:
        st = self.state
        n = st.count
        if self.correction and not self.zeta_from_density:
            self.launcher.split(
                "gravity_zeta",
                lambda part, parts, dim: wp.launch(
                    gk.gravity_zeta,
                    dim=dim,
                    inputs=[part, parts, n, self.grid.id, st.points, st.mass, st.smoothing_length, st.density],
                    outputs=[self.zeta],
                    device=st.device,
                ),
            )
        if self.tree is not None:
            self.tree.build(st.points, st.mass, st.smoothing_length)
            if self.correction:
                self.tree.sort_zeta(self.zeta, st.omega)
            self.tree.gravity(self.G, st.active, F, self.potential)
            return
        self.launcher.split(
            "gravity_direct",
            lambda part, parts, dim: wp.launch(
                self.direct,
                dim=dim,
                inputs=[
                    part,
                    parts,
                    n,
                    st.points,
                    st.mass,
                    st.smoothing_length,
                    st.omega,
                    self.zeta,
                    self.G,
                    self.softening,
                    st.count,
                    st.active,
                ],
                outputs=[F, self.potential],
                device=st.device,
            ),
        )

    def energy(self) -> float:
        """E_grav = 1/2 sum_i m_i potential_i of the last evaluated state (host copy)."""
        return 0.5 * float(np.sum(self.state.mass.numpy().astype(np.float64) * self.potential.numpy()))
