"""Phase 2a, visible pieces: one column's hits become the row runs where each is the nearest surface.

Obstacles that span the camera's height all cover the horizon, so what they cover together is one run of rows
(top, bottom) and each farther one can only add rows above or below it. An obstacle wholly above or below the
camera (a table top) shows its top or bottom face too, back to where the ray leaves it, and switches the
column to general sorted interval lists.
"""

from __future__ import annotations

import math

import numpy as np

from deniednav.jit import kernel
from deniednav.sensors.camera.bundles import Frames, Hits, Pieces, Scene, View
from deniednav.sensors.camera.config import Optics


@kernel(fastmath=True, nrt=False, inline=True)
def heights(o: int, scene: Scene) -> tuple[float, float]:
    """Height range of object ``o`` (a box edge, or a circle numbered after the edges)."""
    segs, circs = scene.segments, scene.circles
    if o < segs.shape[0]:
        return segs[o, 6], segs[o, 7]
    return circs[o - segs.shape[0], 3], circs[o - segs.shape[0], 4]


@kernel(fastmath=True, nrt=False, inline=True)
def box_exit(segs: np.ndarray, box: int, cx: float, cy: float, dx: float, dy: float, t_in: float) -> float:
    """Depth at which the ray ``cam + t d`` leaves the convex footprint of ``box`` (its four edges)."""
    t_out = math.inf
    for s in range(4 * box, 4 * box + 4):
        dn = dx * segs[s, 4] + dy * segs[s, 5]
        if dn > 1e-12:
            t_out = min(t_out, ((segs[s, 0] - cx) * segs[s, 4] + (segs[s, 1] - cy) * segs[s, 5]) / dn)
    return max(t_out, t_in)


@kernel(fastmath=True, nrt=False)
def row_span(y_lo: float, y_hi: float, hgt: int) -> tuple[int, int]:
    """Rows whose centres lie in [y_lo, y_hi] (normalised image height, +1 at the top), clipped to the image."""
    top = int(math.ceil(max((1.0 - y_hi) * 0.5 * hgt - 0.5, -1.0)))
    bottom = int(math.floor(min((1.0 - y_lo) * 0.5 * hgt - 0.5, float(hgt))))
    return max(top, 0), min(bottom, hgt - 1)


@kernel(fastmath=True, nrt=False, inline=True)
def _cover(lows: np.ndarray, highs: np.ndarray, n: int, lo: int, hi: int) -> int:
    """Add rows [lo, hi] to the sorted disjoint intervals ``lows[:n], highs[:n]``; returns their new count."""
    q = 0
    while q < n and highs[q] < lo - 1:
        q += 1
    e = q
    while e < n and lows[e] <= hi + 1:
        lo, hi = min(lo, lows[e]), max(hi, highs[e])
        e += 1
    shift = 1 - (e - q)  # intervals [q, e) become one
    if shift > 0:
        for m in range(n - 1, q - 1, -1):
            lows[m + 1], highs[m + 1] = lows[m], highs[m]
    elif shift < 0:
        for m in range(e, n):
            lows[m + shift], highs[m + shift] = lows[m], highs[m]
    lows[q], highs[q] = lo, hi
    return n + shift


@kernel(fastmath=True, nrt=False, inline=True)
def _add_piece(pieces: Pieces, n: int, first: int, last: int, j: int) -> int:
    pieces.first[n], pieces.last[n], pieces.hit[n] = first, last, j
    return n + 1


@kernel(fastmath=True, nrt=False, inline=True)
def _exit_depth(o: int, t: float, k: float, scene: Scene, view: View, frames: Frames) -> float:
    """Depth at which the ray of slope ``k`` leaves object ``o``, entered at depth ``t``."""
    n_seg = scene.segments.shape[0]
    if o < n_seg:
        dx, dy = view.fx - k * view.fy, view.fy + k * view.fx
        return box_exit(scene.segments, o // 4, view.x, view.y, dx, dy, t)
    return 2.0 * (frames.forward[o - n_seg] + k * frames.left[o - n_seg]) / (1.0 + k * k) - t


@kernel(fastmath=True, nrt=False, inline=True)
def _sort_pieces(pieces: Pieces, n_pc: int) -> None:
    """Insertion sort of the runs by first row."""
    first, last, hit = pieces.first, pieces.last, pieces.hit
    for p in range(1, n_pc):
        a, b, s = first[p], last[p], hit[p]
        q = p
        while q > 0 and first[q - 1] > a:
            first[q], last[q], hit[q] = first[q - 1], last[q - 1], hit[q - 1]
            q -= 1
        first[q], last[q], hit[q] = a, b, s


@kernel(fastmath=True, nrt=False, inline=True)
def visible_pieces(c: int, scene: Scene, view: View, optics: Optics, hits: Hits, frames: Frames, pieces: Pieces) -> int:
    """Split column ``c`` into the row runs where each hit is the nearest surface: ``pieces.first``, ``last``,
    ``hit`` up to the returned count, sorted by first row. Also fills ``pieces.exit_w`` (1 / exit depth of
    each hit)."""
    mount_h, inv_tv, k = optics.mount_height, 1.0 / optics.tan_half_vfov, optics.slopes[c]
    hgt, lows, highs, w_out = optics.row_heights.shape[0], pieces.cover_lo, pieces.cover_hi, pieces.exit_w
    n_pc, n_cov, top, bottom = 0, -1, hgt, -1  # n_cov < 0: still one run
    for j in range(hits.n[c]):  # near to far
        w, o = hits.inv_depth[c, j], hits.obj[c, j]
        z0, z1 = heights(o, scene)
        w_out[j] = w
        floating = z0 > mount_h or z1 < mount_h
        if floating:  # its top or bottom face is in view too, back to where the ray leaves it
            w_out[j] = 1.0 / _exit_depth(o, 1.0 / w, k, scene, view, frames)
        inv_in, inv_out = w * inv_tv, w_out[j] * inv_tv
        y_lo = (z0 - mount_h) * (inv_out if z0 > mount_h else inv_in)
        y_hi = (z1 - mount_h) * (inv_out if z1 < mount_h else inv_in)
        rt, rb = row_span(y_lo, y_hi, hgt)
        if rt > rb:
            continue
        if n_cov < 0 and not floating:
            if top > bottom:
                n_pc, top, bottom = _add_piece(pieces, n_pc, rt, rb, j), rt, rb
            else:
                if rt < top:
                    n_pc, top = _add_piece(pieces, n_pc, rt, top - 1, j), rt
                if rb > bottom:
                    n_pc, bottom = _add_piece(pieces, n_pc, bottom + 1, rb, j), rb
            if top == 0 and bottom == hgt - 1:
                break  # the column is full: the rest is hidden
            continue
        if n_cov < 0:
            n_cov = 0
            if top <= bottom:
                lows[0], highs[0], n_cov = top, bottom, 1
        row = rt
        for q in range(n_cov):  # the parts of [rt, rb] no nearer hit covers
            if highs[q] < row:
                continue
            if lows[q] > rb:
                break
            if lows[q] > row:
                n_pc = _add_piece(pieces, n_pc, row, lows[q] - 1, j)
            row = highs[q] + 1
        if row <= rb:
            n_pc = _add_piece(pieces, n_pc, row, rb, j)
        n_cov = _cover(lows, highs, n_cov, rt, rb)
        if n_cov == 1 and lows[0] == 0 and highs[0] == hgt - 1:
            break
    _sort_pieces(pieces, n_pc)
    return n_pc
