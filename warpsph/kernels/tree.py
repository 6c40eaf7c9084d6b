"""Barnes-Hut tree gravity on the device: Morton codes, a binary radix tree, node moments, walks.

Built from scratch at every force evaluation (the positions change), all launches, no host reads:

1. bounding box: chunked min/max of the positions (``bbox_chunks`` then ``bbox_final``);
2. ``morton_codes``: 63-bit Morton keys (21 bits per axis) of the positions in the box's
   enclosing cube, sorted with ``wp.utils.radix_sort_pairs`` (key, particle index);
3. ``gather_sorted``: positions, masses, h (or a fixed softening length) in Morton order, so
   that every tree node is a contiguous range [first, last] of sorted particles;
4. ``radix_tree``: Karras (2012) binary radix tree over the sorted keys, one thread per internal
   node (duplicate keys are split by their index, so the tree exists for any input); it records
   each node's range and left child, and for each split position s the right child of the node
   split there (``right_of_split``). Those give the walk its "rope" (the next node in depth-first
   order once a node is done): for a node whose range ends at l, the next node is the right child
   of the node split at l, ``right_of_split[l]`` (none if l = N - 1), so the walks are stackless;
5. ``node_moments``: one thread per internal node gathers its own range: mass, centre of mass,
   traceless quadrupole about it, the tight bounding box, the largest h of its members and the
   opening radius b_max / theta (b_max the distance from the centre of mass to the farthest
   box corner). Gather over the range costs O(N depth), 16 N (N = 1e4) to 20 N (1e5) particle
   visits for planet-like sets, a few per cent of a walk, and needs
   neither atomics nor memory fences (a Karras bottom-up pass with atomic counters needs a fence
   between the children's write and the parent's read on a GPU, which Warp does not expose);
6. ``mark_groups``: the walk groups, the largest nodes of at most ``group_size`` particles;
7. ``tree_gravity``: walks, one thread per group (Morton-contiguous, so spatially compact), each
   writing only its own members. The adaptive-softening zeta comes from the density pass
   (kernels/hydro.py, the same pairs r < 2 h_i), put into sorted order by
   ``sorted_zeta_over_omega``.

Opening rule of ``tree_gravity``. The per-particle test

    |x_i - com| > b_max / theta   and   dist(x_i, node box) >= 2 max(h_i, h_max of the node)   (*)

accepts a node (its quadrupole field is used for particle i). The group walk applies (*) to
the group's bounding box (distances from the box, the group's largest h), which implies (*) for
every member; a node failing it is opened, and one of at most ``leaf_size`` particles is decided
member by member with (*) itself: its quadrupole, or its particles one by one. So every pair
closer than 2 max(h_i, h_j) -- the softened pairs and those the adaptive-softening correction
acts on -- is evaluated exactly, with the direct sum's own pair functions (kernels/gravity.py),
and an accepted node never contains particle i.

Why groups: on one CPU core a walk per particle spends about half its time in the branchy node
visits (measured: 23 ns a visit, 560 visits per particle at N = 1e4, theta 0.5). A group of ~11
shares them, and its members' interactions with one node are independent, so the out-of-order
core overlaps them. Opening for the whole group also makes each member's test conservative: at
equal theta the median error is 2x lower than a walk per particle (group_size 1, the most
parallel form, which is what a GPU wants; it is a scene key).

Quadrupoles: with Q = sum_j m_j (3 s s^T - |s|^2 I), s = x_j - com, the field of a node at
r = x_i - com is

    phi = -M/|r| - (r.Q.r) / (2 |r|^5),     a = -M r/|r|^3 + Q r/|r|^5 - 5 (r.Q.r) r / (2 |r|^7).

Node rows (``node``, one per internal node): NODE_COM (3), NODE_MASS, NODE_LO (3), NODE_HI (3),
NODE_HMAX, NODE_OPEN2 ((b_max/theta)^2), NODE_Q (6: xx, xy, xz, yy, yz, zz).
"""

import functools
from dataclasses import dataclass
from typing import Any

import warp as wp

from . import concrete_type
from .gravity import pair_is_near, pair_near, pair_newton, softening_variant
from .pairs.structs import vector_type
from .split import split_index

NODE_COM = wp.constant(0)
NODE_MASS = wp.constant(3)
NODE_LO = wp.constant(4)
NODE_HI = wp.constant(7)
NODE_HMAX = wp.constant(10)
NODE_OPEN2 = wp.constant(11)
NODE_Q = wp.constant(12)
NODE_COLUMNS = 18
MORTON_BITS = 21  # per axis; 63-bit keys (non-negative int64)
VECTORS = ("points", "sorted_points", "acc")  # the generic arrays of 3-vectors


# --------------------------------------------------------------------------- bounding box


# --------------------------------------------------------------------------- Morton keys


@wp.func
def spread_bits(v: wp.int64):
    """Bits 0..20 of v moved to bits 0, 3, 6, ..., 60."""
    x = v & wp.int64(0x1FFFFF)
    x = (x | (x << wp.int64(32))) & wp.int64(0x1F00000000FFFF)
    x = (x | (x << wp.int64(16))) & wp.int64(0x1F0000FF0000FF)
    x = (x | (x << wp.int64(8))) & wp.int64(0x100F00F00F00F00F)
    x = (x | (x << wp.int64(4))) & wp.int64(0x10C30C30C30C30C3)
    x = (x | (x << wp.int64(2))) & wp.int64(0x1249249249249249)
    return x


@wp.func
def cell_coordinate(x: Any, lo: Any, scale: Any):
    """Integer cell 0 .. 2^21 - 1 of coordinate x (non-finite -> 0, so any input gives a tree)."""
    q = (x - lo) * scale
    if not wp.isfinite(q):
        return wp.int64(0)
    q = wp.clamp(q, type(x)(0.0), type(x)(2097151.0))
    return wp.int64(int(q))


# --------------------------------------------------------------------------- radix tree


@wp.func
def bit_length(v: wp.int64):
    """Number of significant bits of a non-negative v (0 for 0)."""
    x = v
    x = x | (x >> wp.int64(1))
    x = x | (x >> wp.int64(2))
    x = x | (x >> wp.int64(4))
    x = x | (x >> wp.int64(8))
    x = x | (x >> wp.int64(16))
    x = x | (x >> wp.int64(32))
    return wp.bit_count(x)


@wp.func
def common_prefix(keys: wp.array(dtype=wp.int64), n: int, i: int, j: int):
    """Karras's delta(i, j): length of the common prefix of keys i and j (64 + that of the
    indices for equal keys), -1 for j outside [0, n)."""
    if j < 0 or j >= n:
        return -1
    a = keys[i]
    b = keys[j]
    if a == b:
        return 64 + 32 - bit_length(wp.int64(i ^ j))
    return 64 - bit_length(a ^ b)


@wp.func
def next_node(right_of_split: wp.array(dtype=wp.int32), n: int, last_index: int):
    """The node after one whose range ends at last_index, in depth-first order (-1: done)."""
    if last_index >= n - 1:
        return -1
    return int(right_of_split[last_index])


# --------------------------------------------------------------------------- node moments


@wp.func
def node_range(first: wp.array(dtype=wp.int32), last: wp.array(dtype=wp.int32), n: int, c: int):
    """(first, last) sorted index of node c (internal or leaf)."""
    if c < n - 1:
        return int(first[c]), int(last[c])
    return c - (n - 1), c - (n - 1)


@wp.func
def group_box(node: wp.array2d(dtype=Any), points: wp.array(dtype=Any), h: wp.array(dtype=Any), n: int, g: int):
    """(box lo, box hi, h_max) of node g (internal or leaf)."""
    if g < n - 1:
        lo = type(points[0])(node[g, NODE_LO], node[g, NODE_LO + 1], node[g, NODE_LO + 2])
        hi = type(points[0])(node[g, NODE_HI], node[g, NODE_HI + 1], node[g, NODE_HI + 2])
        return lo, hi, node[g, NODE_HMAX]
    j = g - (n - 1)
    return points[j], points[j], h[j]


@wp.func
def point_box_distance2(x: Any, lo: Any, hi: Any):
    """Squared distance from point x to the box [lo, hi] (0 inside)."""
    zero = type(x[0])(0.0)
    e = wp.max(wp.max(lo - x, x - hi), type(x)(zero, zero, zero))
    return wp.dot(e, e)


@wp.func
def node_box_distance2(node: wp.array2d(dtype=Any), c: int, lo: Any, hi: Any):
    """Squared distance between the box [lo, hi] and the box of internal node c (0 if they meet)."""
    clo = type(lo)(node[c, NODE_LO], node[c, NODE_LO + 1], node[c, NODE_LO + 2])
    chi = type(lo)(node[c, NODE_HI], node[c, NODE_HI + 1], node[c, NODE_HI + 2])
    zero = type(lo[0])(0.0)
    e = wp.max(wp.max(clo - hi, lo - chi), type(lo)(zero, zero, zero))
    return wp.dot(e, e)


# --------------------------------------------------------------------------- walks
#
# One thread per walk group (a tree node of at most group_size particles, see mark_groups),
# threads launched over the n sorted indices and all but the groups' first ones return at once.
# The walk is done once for the whole group against the group's bounding box (the opening test
# uses the group box's distance from the node: conservative for every member), and each
# interaction is then applied to every member. On one CPU core this amortises the walk's
# branchy node visits over the group and gives the out-of-order core independent members to
# overlap; with group_size 1 it is a walk per particle (the most parallel form, for GPUs).
# The thread writes only its own members' rows: sums go to per-member scratch rows (sorted
# order) that no other thread touches, then to F / potential at the members' indices.


@wp.func
def quadrupole_field(dx: Any, M: Any, qxx: Any, qxy: Any, qxz: Any, qyy: Any, qyz: Any, qzz: Any):
    """Acceleration and potential (per unit G) at dx = x - com of a node of mass M and traceless
    quadrupole Q: a = -M dx/r^3 + Q dx/r^5 - 5 (dx.Q.dx) dx/(2 r^7), phi = -M/r - dx.Q.dx/(2 r^5)."""
    qr = type(dx)(
        qxx * dx[0] + qxy * dx[1] + qxz * dx[2],
        qxy * dx[0] + qyy * dx[1] + qyz * dx[2],
        qxz * dx[0] + qyz * dx[1] + qzz * dx[2],
    )
    rqr = wp.dot(dx, qr)
    inv_r = type(M)(1.0) / wp.sqrt(wp.dot(dx, dx))
    inv_r2 = inv_r * inv_r
    inv_r3 = inv_r * inv_r2
    inv_r5 = inv_r3 * inv_r2
    a = inv_r5 * qr - (M * inv_r3 + type(M)(2.5) * rqr * inv_r5 * inv_r2) * dx
    return a, -(M * inv_r + type(M)(0.5) * rqr * inv_r5)


@dataclass(frozen=True)
class TreeKernels:
    """The kernels of one :func:`tree_kernels` set (the build, in its steps' order, and the walk)."""

    bbox_chunks: wp.Kernel
    bbox_final: wp.Kernel
    morton_codes: wp.Kernel
    gather_sorted: wp.Kernel
    radix_tree: wp.Kernel
    node_moments: wp.Kernel
    clear_groups: wp.Kernel
    mark_groups: wp.Kernel
    sorted_zeta_over_omega: wp.Kernel
    tree_gravity: wp.Kernel


@functools.cache
def tree_kernels(correction: bool, scalar, fixed: bool = False):
    """The tree's kernels in precision ``scalar``, the walk with the Price & Monaghan (2007)
    adaptive-softening correction (``correction``: adaptive h) or without it, or with a fixed
    softening (``fixed``), constants of the generated code (``wp.static``). A fixed softening
    enters at one place: ``gather_sorted`` writes it as every sorted particle's softening length
    in place of h, so the node moments (h_max), the opening test's 2 max(h) and the exact pairs
    all use it, with no change to the walk. One Warp module per option and precision: the build
    kernels do not depend on the option, but a module's compilation has a fixed cost of seconds
    on a CPU, so the set is one. Forward only: nothing differentiates through the tree, and the
    adjoint code would double the module's compile time (15 s -> 8 s on one CPU core)."""
    CORRECTION = bool(correction)
    FIXED = bool(fixed)
    CORRECTION_CODE = 1 if CORRECTION else 0  # pair_near's argument
    vector = vector_type(scalar)
    module = f"warpsph.kernels.tree.{scalar.__name__}_{softening_variant(CORRECTION, FIXED)}"
    wp.set_module_options({"enable_backward": False}, module=module)

    @wp.kernel(module=module)
    def bbox_chunks(points: wp.array(dtype=Any), n: int, chunk: int, partial: wp.array2d(dtype=Any)):
        """Chunk c: componentwise min (columns 0-2) and max (3-5) of points[c*chunk : (c+1)*chunk]."""
        c = wp.tid()
        start = c * chunk
        end = wp.min(start + chunk, n)
        lo = points[start]
        hi = points[start]
        for k in range(start + 1, end):
            p = points[k]
            lo = wp.min(lo, p)
            hi = wp.max(hi, p)
        for a in range(3):
            partial[c, a] = lo[a]
            partial[c, 3 + a] = hi[a]

    @wp.kernel(module=module)
    def bbox_final(partial: wp.array2d(dtype=Any), n_chunks: int, box: wp.array(dtype=Any)):
        """box = (lo x, y, z, hi x, y, z) over the chunks (one thread; min/max are exact, so the
        result does not depend on the chunking)."""
        for a in range(3):
            lo = partial[0, a]
            hi = partial[0, 3 + a]
            for c in range(1, n_chunks):
                lo = wp.min(lo, partial[c, a])
                hi = wp.max(hi, partial[c, 3 + a])
            box[a] = lo
            box[3 + a] = hi

    @wp.kernel(module=module)
    def morton_codes(
        points: wp.array(dtype=Any),
        box: wp.array(dtype=Any),
        keys: wp.array(dtype=wp.int64),
        values: wp.array(dtype=wp.int32),
    ):
        """keys[i] = Morton key of particle i in the cube of side max(box extent) at box lo; values[i] = i."""
        i = wp.tid()
        p = points[i]
        side = wp.max(box[3] - box[0], wp.max(box[4] - box[1], box[5] - box[2]))
        scale = type(side)(0.0)
        if side > type(side)(0.0):
            scale = type(side)(2097151.0) / side
        kx = spread_bits(cell_coordinate(p[0], box[0], scale))
        ky = spread_bits(cell_coordinate(p[1], box[1], scale))
        kz = spread_bits(cell_coordinate(p[2], box[2], scale))
        keys[i] = (kx << wp.int64(2)) | (ky << wp.int64(1)) | kz
        values[i] = wp.int32(i)

    @wp.kernel(module=module)
    def gather_sorted(
        order: wp.array(dtype=wp.int32),
        points: wp.array(dtype=Any),
        mass: wp.array(dtype=Any),
        h: wp.array(dtype=Any),
        softening: Any,
        sorted_points: wp.array(dtype=Any),
        sorted_mass: wp.array(dtype=Any),
        sorted_h: wp.array(dtype=Any),
    ):
        """Positions, masses and softening lengths in Morton order: h, or with a fixed softening
        ``softening`` for every particle (unused otherwise)."""
        k = wp.tid()
        p = order[k]
        sorted_points[k] = points[p]
        sorted_mass[k] = mass[p]
        if wp.static(FIXED):
            sorted_h[k] = softening
        else:
            sorted_h[k] = h[p]

    @wp.kernel(module=module)
    def radix_tree(
        keys: wp.array(dtype=wp.int64),
        n: int,
        first: wp.array(dtype=wp.int32),
        last: wp.array(dtype=wp.int32),
        left: wp.array(dtype=wp.int32),
        right: wp.array(dtype=wp.int32),
        right_of_split: wp.array(dtype=wp.int32),
    ):
        """Internal node i of the Karras (2012, Fig. 4) tree over the n sorted keys.

        Nodes 0 .. n-2 are internal (0 is the root), n-1+j is leaf j (sorted particle j). Writes the
        node's range, its children, and the right child also into right_of_split[split] (each split
        position belongs to exactly one internal node, so no two threads write the same slot)."""
        i = wp.tid()
        d = int(1)
        if common_prefix(keys, n, i, i + 1) < common_prefix(keys, n, i, i - 1):
            d = -1
        delta_min = common_prefix(keys, n, i, i - d)
        l_max = int(2)
        while common_prefix(keys, n, i, i + l_max * d) > delta_min:
            l_max *= 2
        length = int(0)
        t = l_max // 2
        while t >= 1:
            if common_prefix(keys, n, i, i + (length + t) * d) > delta_min:
                length += t
            t = t // 2
        j = i + length * d
        delta_node = common_prefix(keys, n, i, j)
        s = int(0)
        div = int(2)
        while True:
            t = (length + div - 1) // div
            if common_prefix(keys, n, i, i + (s + t) * d) > delta_node:
                s += t
            if t <= 1:
                break
            div *= 2
        split = i + s * d + wp.min(d, 0)
        lo = wp.min(i, j)
        hi = wp.max(i, j)
        left_child = split
        if lo == split:
            left_child = n - 1 + split
        right_child = split + 1
        if hi == split + 1:
            right_child = n - 1 + split + 1
        first[i] = wp.int32(lo)
        last[i] = wp.int32(hi)
        left[i] = wp.int32(left_child)
        right[i] = wp.int32(right_child)
        right_of_split[split] = wp.int32(right_child)

    @wp.kernel(module=module)
    def node_moments(
        part: int,
        parts: int,
        count: int,
        points: wp.array(dtype=Any),
        mass: wp.array(dtype=Any),
        h: wp.array(dtype=Any),
        first: wp.array(dtype=wp.int32),
        last: wp.array(dtype=wp.int32),
        inv_theta2: Any,
        node: wp.array2d(dtype=Any),
    ):
        """Row i of ``node`` from the sorted particles first[i] .. last[i] (module docstring).

        Second moments are summed about the range's first particle (a member, so no cancellation
        beyond the node's own size) and shifted to the centre of mass. A massless node takes its box
        centre as centre (its field is zero)."""
        i = split_index(wp.tid(), part, parts)
        if i >= count:
            return
        f = int(first[i])
        l = int(last[i])
        x0 = points[f]
        zero = type(inv_theta2)(0.0)
        M = zero
        s1 = type(x0)(zero, zero, zero)
        sxx = zero
        sxy = zero
        sxz = zero
        syy = zero
        syz = zero
        szz = zero
        lo = x0
        hi = x0
        hmax = zero
        for k in range(f, l + 1):
            p = points[k]
            m = mass[k]
            d = p - x0
            M += m
            s1 += m * d
            sxx += m * d[0] * d[0]
            sxy += m * d[0] * d[1]
            sxz += m * d[0] * d[2]
            syy += m * d[1] * d[1]
            syz += m * d[1] * d[2]
            szz += m * d[2] * d[2]
            lo = wp.min(lo, p)
            hi = wp.max(hi, p)
            hmax = wp.max(hmax, h[k])
        c = type(inv_theta2)(0.5) * (lo + hi) - x0
        if M > zero:
            c = s1 / M
            sxx -= M * c[0] * c[0]
            sxy -= M * c[0] * c[1]
            sxz -= M * c[0] * c[2]
            syy -= M * c[1] * c[1]
            syz -= M * c[1] * c[2]
            szz -= M * c[2] * c[2]
        else:
            sxx = zero
            sxy = zero
            sxz = zero
            syy = zero
            syz = zero
            szz = zero
        com = x0 + c
        b2 = zero
        for a in range(3):
            e = wp.max(com[a] - lo[a], hi[a] - com[a])
            b2 += e * e
            node[i, NODE_COM + a] = com[a]
            node[i, NODE_LO + a] = lo[a]
            node[i, NODE_HI + a] = hi[a]
        trace = sxx + syy + szz
        three = type(inv_theta2)(3.0)
        node[i, NODE_MASS] = M
        node[i, NODE_HMAX] = hmax
        node[i, NODE_OPEN2] = b2 * inv_theta2
        node[i, NODE_Q + 0] = three * sxx - trace
        node[i, NODE_Q + 1] = three * sxy
        node[i, NODE_Q + 2] = three * sxz
        node[i, NODE_Q + 3] = three * syy - trace
        node[i, NODE_Q + 4] = three * syz
        node[i, NODE_Q + 5] = three * szz - trace

    @wp.kernel(module=module)
    def clear_groups(n: int, group_node: wp.array(dtype=wp.int32)):
        """group_node[k] = -1 (no group starts at sorted index k); for n = 1 the one leaf is the group."""
        k = wp.tid()
        group_node[k] = wp.int32(-1)
        if n == 1:
            group_node[k] = wp.int32(0)

    @wp.kernel(module=module)
    def mark_groups(
        first: wp.array(dtype=wp.int32),
        last: wp.array(dtype=wp.int32),
        left: wp.array(dtype=wp.int32),
        right: wp.array(dtype=wp.int32),
        n: int,
        group_size: int,
        group_node: wp.array(dtype=wp.int32),
    ):
        """Walk groups: the largest nodes holding at most ``group_size`` particles. A child with at
        most group_size particles of a node with more is one (the root, if it is small enough);
        group_node[first of the group] = the group's node. Each node has one parent, so every slot
        is written by at most one thread."""
        i = wp.tid()
        count = int(last[i]) - int(first[i]) + 1
        if count <= group_size:
            if i == 0:
                group_node[0] = wp.int32(0)
            return
        for side in range(2):
            c = int(left[i])
            if side == 1:
                c = int(right[i])
            f, l = node_range(first, last, n, c)
            if l - f + 1 <= group_size:
                group_node[f] = wp.int32(c)

    @wp.kernel(module=module)
    def sorted_zeta_over_omega(
        order: wp.array(dtype=wp.int32),
        zeta: wp.array(dtype=Any),
        omega: wp.array(dtype=Any),
        zeta_over_omega: wp.array(dtype=Any),
    ):
        """zeta/Omega of the particle at sorted position k (zeta from the density pass)."""
        k = wp.tid()
        q = order[k]
        zeta_over_omega[k] = zeta[q] / omega[q]

    @wp.kernel(module=module)
    def tree_gravity(
        part: int,
        parts: int,
        count: int,
        points: wp.array(dtype=Any),
        mass: wp.array(dtype=Any),
        h: wp.array(dtype=Any),
        zeta_over_omega: wp.array(dtype=Any),
        order: wp.array(dtype=wp.int32),
        group_node: wp.array(dtype=wp.int32),
        first: wp.array(dtype=wp.int32),
        last: wp.array(dtype=wp.int32),
        left: wp.array(dtype=wp.int32),
        right_of_split: wp.array(dtype=wp.int32),
        node: wp.array2d(dtype=Any),
        n: int,
        leaf_size: int,
        G: Any,
        active: wp.array(dtype=Any),
        acc: wp.array(dtype=Any),
        pot: wp.array(dtype=Any),
        F: wp.array2d(dtype=Any),
        potential: wp.array(dtype=Any),
    ):
        """Add the gravitational acceleration of each member i of group k to F[i, 3:6] and write
        its potential (same definitions as gravity_direct). A node is accepted for the whole group
        (its quadrupole field applied to every member) when

            dist(com, group box)^2 > (b_max/theta)^2  and  dist(group box, node box) >= 2 max(h_max group, h_max node),

        i.e. when every member passes the per-particle test

            |x_i - com|^2 > (b_max/theta)^2  and  dist(x_i, node box) >= 2 max(h_i, h_max node).   (*)

        A node failing the group test is opened; one of at most ``leaf_size`` particles is instead
        decided member by member: its quadrupole where (*) holds, else its particles one by one
        (Newtonian when x_i is beyond 2 max(h_i, h_max node) of its box, else the direct sum's exact
        pair functions, softening and correction included). So every member sees what a walk of its
        own with the test (*) would give, apart from the nodes its group opened for its neighbours,
        which it sees at finer resolution. ``acc``/``pot`` are the scratch sums (sorted order).
        Only members with active[i] = 1 are written (all of them, except with individual time
        steps), and a group without an active member is not walked."""
        k = split_index(wp.tid(), part, parts)
        if k >= count:
            return
        g = int(group_node[k])
        if g < 0:
            return
        gf, gl = node_range(first, last, n, g)
        awake = int(0)
        for p in range(gf, gl + 1):
            if active[order[p]] != type(G)(0.0):
                awake = 1
        if awake == 0:
            return
        glo, ghi, ghmax = group_box(node, points, h, n, g)
        zero = type(G)(0.0)
        two = type(G)(2.0)
        for p in range(gf, gl + 1):
            acc[p] = type(glo)(zero, zero, zero)
            pot[p] = zero
        current = int(0)
        while current >= 0:
            f, l = node_range(first, last, n, current)
            if current < n - 1:
                c = type(glo)(node[current, NODE_COM], node[current, NODE_COM + 1], node[current, NODE_COM + 2])
                node_hmax = node[current, NODE_HMAX]
                open2 = node[current, NODE_OPEN2]
                soft = two * wp.max(ghmax, node_hmax)
                group_accepts = False
                if point_box_distance2(c, glo, ghi) > open2:
                    group_accepts = node_box_distance2(node, current, glo, ghi) >= soft * soft
                if group_accepts or l - f + 1 <= leaf_size:
                    M = node[current, NODE_MASS]
                    qxx = node[current, NODE_Q + 0]
                    qxy = node[current, NODE_Q + 1]
                    qxz = node[current, NODE_Q + 2]
                    qyy = node[current, NODE_Q + 3]
                    qyz = node[current, NODE_Q + 4]
                    qzz = node[current, NODE_Q + 5]
                    clo = type(glo)(node[current, NODE_LO], node[current, NODE_LO + 1], node[current, NODE_LO + 2])
                    chi = type(glo)(node[current, NODE_HI], node[current, NODE_HI + 1], node[current, NODE_HI + 2])
                    for p in range(gf, gl + 1):
                        xp = points[p]
                        hp = h[p]
                        dx = xp - c
                        soft_p = two * wp.max(hp, node_hmax)
                        beyond = group_accepts
                        if not beyond:
                            beyond = point_box_distance2(xp, clo, chi) >= soft_p * soft_p
                        if beyond and (group_accepts or wp.dot(dx, dx) > open2):
                            a, q = quadrupole_field(dx, M, qxx, qxy, qxz, qyy, qyz, qzz)
                            acc[p] = acc[p] + a
                            pot[p] = pot[p] + q
                        elif beyond:
                            # x_p is beyond every member's softening: Newtonian pairs (p is not a member)
                            ap = acc[p]
                            up = pot[p]
                            for j in range(f, l + 1):
                                dxj = xp - points[j]
                                a, q = pair_newton(dxj, wp.dot(dxj, dxj), mass[j])
                                ap += a
                                up += q
                            acc[p] = ap
                            pot[p] = up
                        else:
                            ap = acc[p]
                            up = pot[p]
                            zp = zero
                            if wp.static(CORRECTION):
                                zp = zeta_over_omega[p]
                            for j in range(f, l + 1):
                                if j != p:
                                    dxj = xp - points[j]
                                    r2 = wp.dot(dxj, dxj)
                                    hj = h[j]
                                    if pair_is_near(r2, hp, hj):
                                        zj = zero
                                        if wp.static(CORRECTION):
                                            zj = zeta_over_omega[j]
                                        a, q = pair_near(dxj, r2, hp, hj, mass[j], zp, zj, CORRECTION_CODE)
                                        ap += a
                                        up += q
                                    else:
                                        a, q = pair_newton(dxj, r2, mass[j])
                                        ap += a
                                        up += q
                            acc[p] = ap
                            pot[p] = up
                    current = next_node(right_of_split, n, l)
                else:
                    current = int(left[current])
            else:
                # a single particle (a leaf child of a node with more than leaf_size)
                j = f
                xj = points[j]
                hj = h[j]
                mj = mass[j]
                zj = zero
                if wp.static(CORRECTION):
                    zj = zeta_over_omega[j]
                for p in range(gf, gl + 1):
                    if p != j:
                        dxj = points[p] - xj
                        r2 = wp.dot(dxj, dxj)
                        hp = h[p]
                        if pair_is_near(r2, hp, hj):
                            zp = zero
                            if wp.static(CORRECTION):
                                zp = zeta_over_omega[p]
                            a, q = pair_near(dxj, r2, hp, hj, mj, zp, zj, CORRECTION_CODE)
                            acc[p] = acc[p] + a
                            pot[p] = pot[p] + q
                        else:
                            a, q = pair_newton(dxj, r2, mj)
                            acc[p] = acc[p] + a
                            pot[p] = pot[p] + q
                current = next_node(right_of_split, n, l)
        for p in range(gf, gl + 1):
            i = order[p]
            if active[i] == type(G)(0.0):
                continue
            a = acc[p]
            F[i, 3] = F[i, 3] + G * a[0]
            F[i, 4] = F[i, 4] + G * a[1]
            F[i, 5] = F[i, 5] + G * a[2]
            potential[i] = G * pot[p]

    kernels = TreeKernels(
        bbox_chunks,
        bbox_final,
        morton_codes,
        gather_sorted,
        radix_tree,
        node_moments,
        clear_groups,
        mark_groups,
        sorted_zeta_over_omega,
        tree_gravity,
    )
    for kernel in vars(kernels).values():
        if kernel.is_generic:
            wp.overload(kernel, [concrete_type(a, scalar, vector, VECTORS) for a in kernel.adj.args])
    return kernels
