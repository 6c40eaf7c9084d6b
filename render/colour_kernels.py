"""Warp kernel that turns a frame's projected maps into the RGB texture the drawer shows (CPU and
CUDA alike): one thread per BLOCK map rows (first_row + BLOCK tid ...), so a frame's colours
cost a few milliseconds, not the ~0.1 s of the same steps in numpy.

Input: ``maps`` (nq, nx, ny) as render.maps.project returns them, Sigma first, then, for a body
blend, Sigma_b = sum over body b's particles for every body but the last. Output: (ny, nx, 3)
uint8, row 0 at the bottom (the map's transpose: render/map_scene.py's texture layout).

Colour of pixel (i, k), as render/map_view.py describes: level = (log10 max(Sigma, lo) - log10
lo) / (log10 hi - log10 lo) clipped to 0..1 (0 where Sigma <= 0 or NaN); the table entry
int(255 level + 1/2); without bodies that entry of ``tables[0]``, with them sum_b f_b tables[b],
f_b = Sigma_b / Sigma clipped to 0..1 and the last body's f = 1 - the others' (clipped).
"""

import warp as wp

BLOCK = 16  # map rows per thread: the output is the transpose, so a thread walks 16 rows
# side by side and writes 16 neighbouring pixels of each output row


@wp.kernel
def colour_maps(
    maps: wp.array3d(dtype=wp.float64),
    log_lo: wp.float64,
    inv_span: wp.float64,
    n_bodies: int,
    tables: wp.array3d(dtype=wp.float32),
    first_row: int,
    last_row: int,
    out: wp.array3d(dtype=wp.uint8),
):
    i0 = first_row + wp.tid() * BLOCK
    i1 = wp.min(i0 + BLOCK, last_row)
    lo = float(log_lo)
    scale = float(inv_span)
    k = int(0)
    while k < maps.shape[2]:
        i = i0
        while i < i1:
            s = float(maps[0, i, k])  # float32: ample for 256 levels and 8-bit blends
            level = float(0.0)
            if s > 0.0:  # False for NaN too
                level = wp.clamp((wp.log10(s) - lo) * scale, 0.0, 1.0)
            c = wp.clamp(int(level * 255.0 + 0.5), 0, 255)
            r = tables[0, c, 0]
            g = tables[0, c, 1]
            bl = tables[0, c, 2]
            if n_bodies > 0:
                r = float(0.0)
                g = float(0.0)
                bl = float(0.0)
                if s > 0.0:
                    inv_s = 1.0 / s
                    rest = float(1.0)
                    b = int(0)
                    while b < n_bodies - 1:
                        f = wp.clamp(float(maps[1 + b, i, k]) * inv_s, 0.0, 1.0)
                        rest = rest - f
                        r = r + f * tables[b, c, 0]
                        g = g + f * tables[b, c, 1]
                        bl = bl + f * tables[b, c, 2]
                        b += 1
                    f = wp.clamp(rest, 0.0, 1.0)
                    r = r + f * tables[b, c, 0]
                    g = g + f * tables[b, c, 1]
                    bl = bl + f * tables[b, c, 2]
            out[k, i, 0] = wp.uint8(int(wp.clamp(r, 0.0, 1.0) * 255.0 + 0.5))
            out[k, i, 1] = wp.uint8(int(wp.clamp(g, 0.0, 1.0) * 255.0 + 0.5))
            out[k, i, 2] = wp.uint8(int(wp.clamp(bl, 0.0, 1.0) * 255.0 + 0.5))
            i += 1
        k += 1
