"""Phase 1, collect: every obstacle's hits in the columns it covers, in a per-column list nearest first.

Obstacles outer, only the columns inside each one's projected interval inner; back faces are culled and edges
clipped at the near plane. A hit is kept as its inverse depth (rows scale with 1 / depth, so this spares a
division per hit) and its object: a box edge, or a cylinder numbered after the edges.
"""

from __future__ import annotations

import math

from deniednav.jit import kernel
from deniednav.sensors.camera.bundles import Frames, Hits, Scene, View
from deniednav.sensors.camera.config import MAX_HITS, NEAR, Optics


@kernel(fastmath=True, nrt=False)
def column_of(k: float, pw: float, wid: int) -> float:
    """Fractional column whose ray has slope ``k`` (left per forward)."""
    return 0.5 * wid - 0.5 - k / pw


@kernel(fastmath=True, nrt=False)
def circle_columns(f: float, lat: float, r: float, pw: float, wid: int) -> tuple[int, int]:
    """Columns whose rays may meet a disk of radius ``r`` at (f, lat) in the camera frame; empty if c0 > c1."""
    d2 = f * f + lat * lat
    if d2 <= r * r:
        return 0, wid - 1  # the camera is inside the disk
    if f > r:  # wholly in front: the two tangent slopes
        den = f * f - r * r
        sq = r * math.sqrt(d2 - r * r)
        k_hi, k_lo = (f * lat + sq) / den, (f * lat - sq) / den
    else:  # beside or behind: the part of its angular interval in front of the camera
        centre, spread = math.atan2(lat, f), math.asin(r / math.sqrt(d2))
        lo, hi = max(centre - spread, -0.5 * math.pi + 1e-9), min(centre + spread, 0.5 * math.pi - 1e-9)
        if lo >= hi:
            return 0, -1
        k_hi, k_lo = math.tan(hi), math.tan(lo)
    c0 = int(math.ceil(max(column_of(k_hi, pw, wid), -1.0)))
    c1 = int(math.floor(min(column_of(k_lo, pw, wid), float(wid))))
    return max(c0, 0), min(c1, wid - 1)


@kernel(fastmath=True, nrt=False, inline=True)
def insert(c: int, w: float, o: int, hits: Hits) -> None:
    """Insert a hit (inverse depth, object) into column ``c``'s list, nearest first; a full list drops the
    farthest."""
    cnt, col_w, col_o = hits.n, hits.inv_depth, hits.obj
    j = cnt[c]
    if j == MAX_HITS:
        if w <= col_w[c, j - 1]:
            return
        j -= 1
    else:
        cnt[c] = j + 1
    while j > 0 and col_w[c, j - 1] < w:
        col_w[c, j], col_o[c, j] = col_w[c, j - 1], col_o[c, j - 1]
        j -= 1
    col_w[c, j], col_o[c, j] = w, o


@kernel(fastmath=True, nrt=False, inline=True)
def _inside_box(b: int, frames: Frames) -> None:
    """Camera-frame data of a box whose footprint holds the camera (met at the near plane from inside)."""
    frames.dist[b], frames.normal_f[b], frames.normal_l[b], frames.u_origin[b] = -NEAR, -1.0, 0.0, 0.0
    frames.tangent_f[b], frames.tangent_l[b], frames.length[b] = 0.0, 0.0, 0.0


@kernel(fastmath=True, nrt=False, inline=True)
def collect_segments(scene: Scene, view: View, optics: Optics, hits: Hits, frames: Frames) -> None:
    """Add every front-facing box edge's hit in every column it covers; keep its camera-frame data in frames.

    A camera inside the footprint of a box wholly below or above it (a robot over a low shelf board) sees no
    edge from the front; every column then gets a hit at the near plane, whose top or bottom face reaches to
    where the ray leaves the box."""
    segs, kcol = scene.segments, optics.slopes
    cx, cy, fx, fy = view.x, view.y, view.fx, view.fy
    mount_h, pw, w_min, wid = optics.mount_height, optics.column_slope, 1.0 / optics.max_depth, kcol.shape[0]
    behind = 0
    for s in range(segs.shape[0]):
        ax, ay, nx, ny = segs[s, 0] - cx, segs[s, 1] - cy, segs[s, 4], segs[s, 5]
        dist = ax * nx + ay * ny
        behind = (behind if s % 4 else 0) + (dist >= 0.0)
        if behind == 4 and (segs[s, 6] > mount_h or segs[s, 7] < mount_h):
            _inside_box(s - 3, frames)
            for c in range(wid):
                insert(c, 1.0 / NEAR, s - 3, hits)
        if dist >= 0.0:
            continue  # back face: hidden behind its box's front faces
        bx, by = segs[s, 2] - cx, segs[s, 3] - cy
        # Endpoints in the camera frame (forward, left), clipped to the near plane.
        fa, la, fb, lb = ax * fx + ay * fy, ay * fx - ax * fy, bx * fx + by * fy, by * fx - bx * fy
        if fa < NEAR and fb < NEAR:
            continue
        if fa < NEAR:
            la, fa = la + (lb - la) * (NEAR - fa) / (fb - fa), NEAR
        elif fb < NEAR:
            lb, fb = lb + (la - lb) * (NEAR - fb) / (fa - fb), NEAR
        ca, cb = column_of(la / fa, pw, wid), column_of(lb / fb, pw, wid)
        c0 = max(int(math.ceil(max(min(ca, cb), -1.0))), 0)
        c1 = min(int(math.floor(min(max(ca, cb), float(wid)))), wid - 1)
        if c0 > c1:
            continue
        nf, nl = nx * fx + ny * fy, ny * fx - nx * fy
        ex, ey = -ny, nx  # the unit tangent, a to b (the edges run counter-clockwise)
        length = (bx - ax) * ex + (by - ay) * ey
        frames.dist[s], frames.normal_f[s], frames.normal_l[s] = dist, nf, nl
        frames.u_origin[s] = -(ax * ex + ay * ey)
        frames.tangent_f[s], frames.tangent_l[s], frames.length[s] = ex * fx + ey * fy, ey * fx - ex * fy, length
        inv_dist = 1.0 / dist
        for c in range(c0, c1 + 1):
            w = (nf + kcol[c] * nl) * inv_dist  # 1 / depth; <= 0 for grazing rays
            if w >= w_min and w < 1.0 / NEAR:
                insert(c, w, s, hits)


@kernel(fastmath=True, nrt=False, inline=True)
def collect_circles(scene: Scene, view: View, optics: Optics, hits: Hits, frames: Frames) -> None:
    """Add every cylinder's nearest hit in every column it covers; keep its camera-frame centre in frames."""
    circs, kcol, n_seg = scene.circles, optics.slopes, scene.segments.shape[0]
    cx, cy, fx, fy = view.x, view.y, view.fx, view.fy
    for q in range(circs.shape[0]):
        ox, oy, r = circs[q, 0] - cx, circs[q, 1] - cy, circs[q, 2]
        f, lat = ox * fx + oy * fy, oy * fx - ox * fy
        cc = f * f + lat * lat - r * r
        if cc <= 0.0:
            continue  # camera inside the cylinder
        frames.forward[q], frames.left[q] = f, lat
        c0, c1 = circle_columns(f, lat, r, optics.column_slope, kcol.shape[0])
        inv_cc, w_min = 1.0 / cc, 1.0 / optics.max_depth
        for c in range(c0, c1 + 1):
            k = kcol[c]
            a, b = 1.0 + k * k, f + k * lat
            disc = b * b - a * cc
            if disc >= 0.0:
                w = (b + math.sqrt(disc)) * inv_cc  # 1 / the nearer root: the roots multiply to cc / a
                if w >= w_min and w < 1.0 / NEAR:
                    insert(c, w, n_seg + q, hits)
