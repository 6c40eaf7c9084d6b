"""Warp kernels that spread SPH particles onto image grids (one Warp module; CPU and CUDA alike).

Each kernel takes one particle per thread and adds its contribution to the pixels its kernel
support covers (a scatter: ``wp.atomic_add``, so a CUDA launch of all particles is safe; on the
CPU each host thread gets its own output array, see render/maps.py).

Pixel grid: ``nx`` by ``ny`` pixels of size ``dx`` by ``dy``, lower-left corner (x0, y0); pixel
(i, j) has its centre at (x0 + (i + 1/2) dx, y0 + (j + 1/2) dy). Outputs are ``(nq, nx, ny)``:
one map per column of ``weights`` (what each particle carries: m_j, m_j q_j, ...), x along the
first pixel axis.

project_particles -- line-of-sight projection, Sigma(R) = sum_j w_j W_2(|R - R_j|, h_j) with
    W_2(R, h) = F(R/h) / h^2 the line-of-sight integral of the 3-D cubic spline (F is tabulated
    in ``table`` at equal steps of q^2 on [0, 4], the support q < 2; see render/maps.py). Normalised exactly (Borrow &
    Kelly 2021, as swiftsimio's renormalised backend): a particle whose support spans fewer than
    ``renormalise_below`` pixels has its pixel-centre weights divided by their sum over every
    pixel of the infinite grid, so it puts exactly w_j into the image (less what lies outside
    the field); a particle whose support holds no pixel centre puts all of w_j into the pixel
    it lies in. A larger one uses 1/h^2, where the pixel sum equals it to better than 1e-6.
add_coarse_level -- adds a coarser level's map (pixels 2^L times as large, one pixel of margin
    around the field) into the image, bilinearly interpolated at the image's pixel centres: how
    particles too large for the image's pixels are drawn (render/maps.py, the level rule).
slice_particles -- SPH interpolation at the plane z = z0 along the projection axis,
    A(R, z0) = sum_j w_j W_3(sqrt(|R - R_j|^2 + (z0 - z_j)^2), h_j), the 3-D cubic spline.
grid_particles -- the same in 3-D at voxel centres, for volume rendering.
"""

import warp as wp

from warpsph.kernels.smoothing import kernel_w


@wp.func
def projected_shape(u: wp.float64, table: wp.array(dtype=wp.float64)):
    """F(q) of the projected cubic spline at table position u = q^2 n / 4 (n = len(table) - 1),
    linear between the table's entries; 0 outside the support q < 2."""
    k = int(u)
    if k >= table.shape[0] - 1:
        return wp.float64(0.0)
    t = u - wp.float64(k)
    return table[k] + (table[k + 1] - table[k]) * t


@wp.kernel
def project_particles(
    positions: wp.array(dtype=wp.vec3d),
    smoothing_length: wp.array(dtype=wp.float64),
    weights: wp.array2d(dtype=wp.float64),
    axis_x: int,
    axis_y: int,
    x0: wp.float64,
    y0: wp.float64,
    dx: wp.float64,
    dy: wp.float64,
    table: wp.array(dtype=wp.float64),
    renormalise_below: wp.float64,
    first: int,
    out: wp.array3d(dtype=wp.float64),
):
    j = first + wp.tid()
    nq = out.shape[0]
    nx = out.shape[1]
    ny = out.shape[2]
    p = positions[j]
    h = smoothing_length[j]
    if not (h > wp.float64(0.0)):
        return
    px = (p[axis_x] - x0) / dx - wp.float64(0.5)  # position in pixel-centre units
    py = (p[axis_y] - y0) / dy - wp.float64(0.5)
    rx = wp.float64(2.0) * h / dx  # support radius in pixels
    ry = wp.float64(2.0) * h / dy
    half = wp.float64(0.5)
    if px + rx < -half or py + ry < -half:
        return
    if px - rx > wp.float64(nx) - half or py - ry > wp.float64(ny) - half:
        return
    if not (px == px and py == py):  # NaN position
        return
    inv_h2 = wp.float64(1.0) / (h * h)
    to_table = inv_h2 * wp.float64(table.shape[0] - 1) * wp.float64(0.25)  # r^2 -> table position
    support2 = wp.float64(4.0) * h * h
    norm = inv_h2  # W_2 = F(q) / h^2
    if wp.max(rx, ry) < renormalise_below:
        # sum of F over every pixel centre the support holds, inside the field or not
        total = wp.float64(0.0)
        i = int(wp.ceil(px - rx))
        i_end = int(wp.floor(px + rx))
        while i <= i_end:
            ex = (wp.float64(i) - px) * dx
            chord = wp.sqrt(wp.max(support2 - ex * ex, wp.float64(0.0))) / dy  # half-width of the row
            k = int(wp.ceil(py - chord))
            k_end = int(wp.floor(py + chord))
            while k <= k_end:
                ey = (wp.float64(k) - py) * dy
                total += projected_shape((ex * ex + ey * ey) * to_table, table)
                k += 1
            i += 1
        if total > wp.float64(0.0):
            norm = wp.float64(1.0) / (total * dx * dy)
        else:
            # smaller than a pixel: all of it into the pixel that holds the particle
            ci = int(wp.floor(px + half))
            cj = int(wp.floor(py + half))
            if ci >= 0 and ci < nx and cj >= 0 and cj < ny:
                for q in range(nq):
                    wp.atomic_add(out, q, ci, cj, weights[j, q] / (dx * dy))
            return
    w0 = weights[j, 0] * norm
    ey_step = dy * dy * to_table  # table position of pixel (i, k): ex^2 to_table + e^2 ey_step
    last = table.shape[0] - 2  # the last interval's first entry
    # while loops with integer counters: Warp's range() loops cost about twice as much per pixel
    # on the CPU. Along a row the table position is updated by its differences, u(e + 1) - u(e)
    # = (2 e + 1) ey_step, rounding error ~1e-13 of the table's span.
    i = wp.max(int(wp.ceil(px - rx)), 0)
    i_end = wp.min(int(wp.floor(px + rx)), nx - 1)
    while i <= i_end:
        ex = (wp.float64(i) - px) * dx
        chord = wp.sqrt(wp.max(support2 - ex * ex, wp.float64(0.0))) / dy
        k = wp.max(int(wp.ceil(py - chord)), 0)
        k_end = wp.min(int(wp.floor(py + chord)), ny - 1)
        e = wp.float64(k) - py
        u = ex * ex * to_table + e * e * ey_step
        du = (wp.float64(2.0) * e + wp.float64(1.0)) * ey_step
        ddu = wp.float64(2.0) * ey_step
        if nq == 1:
            while k <= k_end:
                c = wp.min(int(u), last)  # u >= 0 up to round-off: int() is floor
                f = table[c] + (table[c + 1] - table[c]) * (u - wp.float64(c))
                wp.atomic_add(out, 0, i, k, w0 * f)
                u = u + du
                du = du + ddu
                k += 1
        else:
            while k <= k_end:
                c = wp.min(int(u), last)
                f = norm * (table[c] + (table[c + 1] - table[c]) * (u - wp.float64(c)))
                for q in range(nq):
                    wp.atomic_add(out, q, i, k, weights[j, q] * f)
                u = u + du
                du = du + ddu
                k += 1
        i += 1


@wp.kernel
def add_coarse_level(
    coarse: wp.array3d(dtype=wp.float64),
    factor: int,
    first_row: int,
    out: wp.array3d(dtype=wp.float64),
):
    """out[q, i, k] += the bilinear interpolant of ``coarse`` at pixel (i, k)'s centre, for the
    rows i = first_row + tid. Coarse pixel (I, K) covers the image pixels I' = (I - 1) factor ..
    I factor - 1 (a margin of one coarse pixel on each side), so image pixel i's centre lies at
    coarse position (i + 1/2) / factor + 1/2 in units of coarse pixel centres. Bilinear weights
    sum to 1 at every point and, for an integer factor, their sum over the image pixels that
    sample one coarse pixel is factor^2: the level's integral carries over exactly."""
    i = first_row + wp.tid()
    if i >= out.shape[1]:
        return
    inv = wp.float64(1.0) / wp.float64(factor)
    cx = (wp.float64(i) + wp.float64(0.5)) * inv + wp.float64(0.5)
    ci = int(cx)  # cx > 0: int() is floor
    tx = cx - wp.float64(ci)
    for q in range(out.shape[0]):
        k = int(0)
        while k < out.shape[2]:
            cy = (wp.float64(k) + wp.float64(0.5)) * inv + wp.float64(0.5)
            ck = int(cy)
            ty = cy - wp.float64(ck)
            low = coarse[q, ci, ck] + (coarse[q, ci, ck + 1] - coarse[q, ci, ck]) * ty
            high = coarse[q, ci + 1, ck] + (coarse[q, ci + 1, ck + 1] - coarse[q, ci + 1, ck]) * ty
            out[q, i, k] = out[q, i, k] + low + (high - low) * tx
            k += 1


@wp.kernel
def slice_particles(
    positions: wp.array(dtype=wp.vec3d),
    smoothing_length: wp.array(dtype=wp.float64),
    weights: wp.array2d(dtype=wp.float64),
    axis_x: int,
    axis_y: int,
    axis_z: int,
    z0: wp.float64,
    x0: wp.float64,
    y0: wp.float64,
    dx: wp.float64,
    dy: wp.float64,
    first: int,
    out: wp.array3d(dtype=wp.float64),
):
    j = first + wp.tid()
    nq = out.shape[0]
    nx = out.shape[1]
    ny = out.shape[2]
    p = positions[j]
    h = smoothing_length[j]
    dz = p[axis_z] - z0
    if not (h > wp.float64(0.0)) or wp.abs(dz) >= wp.float64(2.0) * h:
        return
    px = (p[axis_x] - x0) / dx - wp.float64(0.5)
    py = (p[axis_y] - y0) / dy - wp.float64(0.5)
    reach = wp.sqrt(wp.float64(4.0) * h * h - dz * dz)  # radius of the support's cut by the plane
    rx = reach / dx
    ry = reach / dy
    half = wp.float64(0.5)
    if px + rx < -half or py + ry < -half or px - rx > wp.float64(nx) - half or py - ry > wp.float64(ny) - half:
        return
    if not (px == px and py == py):
        return
    for i in range(wp.max(int(wp.ceil(px - rx)), 0), wp.min(int(wp.floor(px + rx)), nx - 1) + 1):
        ex = (wp.float64(i) - px) * dx
        chord = wp.sqrt(wp.max(reach * reach - ex * ex, wp.float64(0.0))) / dy
        for k in range(wp.max(int(wp.ceil(py - chord)), 0), wp.min(int(wp.floor(py + chord)), ny - 1) + 1):
            ey = (wp.float64(k) - py) * dy
            w = kernel_w(wp.sqrt(ex * ex + ey * ey + dz * dz), h, 3)
            if w > wp.float64(0.0):
                for q in range(nq):
                    wp.atomic_add(out, q, i, k, weights[j, q] * w)


@wp.kernel
def grid_particles(
    positions: wp.array(dtype=wp.vec3d),
    smoothing_length: wp.array(dtype=wp.float64),
    masses: wp.array(dtype=wp.float64),
    origin: wp.vec3d,
    spacing: wp.float64,
    first: int,
    out: wp.array3d(dtype=wp.float64),
):
    """rho(voxel centre) = sum_j m_j W_3(|r - r_j|, h_j) on a cubic-voxel grid."""
    j = first + wp.tid()
    p = positions[j]
    h = smoothing_length[j]
    if not (h > wp.float64(0.0)):
        return
    c = (p - origin) / spacing - wp.vec3d(wp.float64(0.5), wp.float64(0.5), wp.float64(0.5))
    r = wp.float64(2.0) * h / spacing
    if not (c[0] == c[0] and c[1] == c[1] and c[2] == c[2]):
        return
    for a in range(3):
        if c[a] + r < wp.float64(-1.0) or c[a] - r > wp.float64(out.shape[a]):
            return
    lo0 = wp.max(int(wp.ceil(c[0] - r)), 0)
    hi0 = wp.min(int(wp.floor(c[0] + r)), out.shape[0] - 1)
    lo1 = wp.max(int(wp.ceil(c[1] - r)), 0)
    hi1 = wp.min(int(wp.floor(c[1] + r)), out.shape[1] - 1)
    lo2 = wp.max(int(wp.ceil(c[2] - r)), 0)
    hi2 = wp.min(int(wp.floor(c[2] + r)), out.shape[2] - 1)
    for a in range(lo0, hi0 + 1):
        for b in range(lo1, hi1 + 1):
            for d in range(lo2, hi2 + 1):
                e = (wp.vec3d(wp.float64(a), wp.float64(b), wp.float64(d)) - c) * spacing
                w = kernel_w(wp.length(e), h, 3)
                if w > wp.float64(0.0):
                    wp.atomic_add(out, a, b, d, masses[j] * w)
