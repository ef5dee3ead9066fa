"""The goal sphere: the only surface that is not an extrusion, drawn as a layer of row runs per column.

The rays of a column that meet the sphere form one or two ranges of Y (the tangent of elevation) given by a
quadratic, cut into row runs and depth tested against the column's visible runs and the floor. Rows are ray
traced one by one only where a surface cuts through the sphere's depths.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from deniednav.jit import kernel
from deniednav.sensors.camera.bundles import Events, Scene, Sphere, View, Workspace
from deniednav.sensors.camera.collect import circle_columns
from deniednav.sensors.camera.config import NEAR, Optics
from deniednav.sensors.camera.events import GOAL_EVENT, emit
from deniednav.sensors.camera.pieces import heights, row_span


class GoalColumn(NamedTuple):
    """One column's view of the goal sphere."""

    c: int
    """The column."""
    k: float
    """Its ray slope (left per forward)."""
    sphere: Sphere
    n_pieces: int
    """Visible runs of the column (in the workspace's pieces)."""


class SphereDepths(NamedTuple):
    """The depths the sphere's part in one column spans (forward, like the hits')."""

    near: float
    far: float
    exact: bool
    """False where the sphere's floor disk reaches under the camera: every row is then traced."""


@kernel(fastmath=True, nrt=False, inline=True)
def goal_sphere(view: View, goal_x: float, goal_y: float, optics: Optics) -> tuple[Sphere, int, int]:
    """The goal sphere in the camera frame and the columns it may be in (none if the camera is inside it)."""
    mount_h, g_rad = optics.mount_height, optics.goal_radius
    gx, gy = goal_x - view.x, goal_y - view.y
    sphere = Sphere(gx * view.fx + gy * view.fy, gy * view.fx - gx * view.fy, optics.goal_height - mount_h, g_rad)
    g0, g1 = circle_columns(sphere.forward, sphere.left, g_rad, optics.column_slope, optics.slopes.shape[0])
    if sphere.forward**2 + sphere.left**2 + sphere.up**2 <= g_rad * g_rad:
        g1 = -1  # camera inside the sphere: nothing to draw
    return sphere, g0, g1


@kernel(fastmath=True, nrt=False, inline=True)
def _depth_at(r: int, y: float, col: GoalColumn, scene: Scene, work: Workspace, mount_h: float) -> float:
    """Depth of the nearest surface at row ``r`` of a column (``y``: the row's tangent of elevation)."""
    pieces, hits = work.pieces, work.hits
    for p in range(col.n_pieces):
        if pieces.first[p] <= r <= pieces.last[p]:
            t = 1.0 / hits.inv_depth[col.c, pieces.hit[p]]
            z0, z1 = heights(hits.obj[col.c, pieces.hit[p]], scene)
            if z0 <= mount_h + t * y <= z1:
                return t
            return ((z0 if z0 > mount_h else z1) - mount_h) / y  # on a cap
    return -mount_h / y if y < 0.0 else math.inf


@kernel(fastmath=True, nrt=False, inline=True)
def _emit_run(events: Events, c: int, r0: int, r1: int, last: int) -> int:
    """Goal-layer events: the goal shows in rows r0..r1 of column ``c``."""
    last = emit(events, c, r0, GOAL_EVENT | 1, last)
    if r1 + 1 < events.counts.shape[0]:
        last = emit(events, c, r1 + 1, GOAL_EVENT, last)
    return last


@kernel(fastmath=True, nrt=False, inline=True)
def _emit_goal_rows(col: GoalColumn, r0: int, r1: int, scene: Scene, optics: Optics, work: Workspace, last: int) -> int:
    """Goal-layer events for rows r0..r1 of the column, ray tracing the sphere and depth testing each row."""
    sf, sl, sz, rad, k = col.sphere.forward, col.sphere.left, col.sphere.up, col.sphere.radius, col.k
    a0, b0 = 1.0 + k * k, sf + k * sl
    cc = sf * sf + sl * sl + sz * sz - rad * rad
    start = -1
    for r in range(r0, r1 + 1):
        y = optics.row_heights[r] * optics.tan_half_vfov
        a, b = a0 + y * y, b0 + y * sz
        d = b * b - a * cc
        seen = False
        if d >= 0.0:
            ts = (b - math.sqrt(d)) / a
            seen = NEAR < ts < _depth_at(r, y, col, scene, work, optics.mount_height)
        if seen and start < 0:
            start = r
        elif not seen and start >= 0:
            last = _emit_run(work.events, col.c, start, r - 1, last)
            start = -1
    if start >= 0:
        last = _emit_run(work.events, col.c, start, r1, last)
    return last


@kernel(fastmath=True, nrt=False, inline=True)
def emit_goal(c: int, sphere: Sphere, n_pc: int, scene: Scene, optics: Optics, work: Workspace) -> None:
    """Goal-layer events of column ``c``: the rows where the goal sphere is the nearest surface.

    The rays of the column that meet the sphere form one or two ranges of Y (the tangent of elevation) given
    by a quadratic; only rays with ray . centre > 0 meet it in front. The floor cuts them at the ray through
    the sphere's nearest floor point."""
    col = GoalColumn(c, optics.slopes[c], sphere, n_pc)
    sf, sl, sz, rad, k = sphere.forward, sphere.left, sphere.up, sphere.radius, col.k
    mount_h, hgt = optics.mount_height, optics.row_heights.shape[0]
    a0, b0 = 1.0 + k * k, sf + k * sl
    cc = sf * sf + sl * sl + sz * sz - rad * rad
    # A ray meets the sphere where (b0 + Y sz)^2 >= (a0 + Y^2) cc: alpha Y^2 + beta Y + gamma >= 0.
    alpha, beta, gamma = rad * rad - sf * sf - sl * sl, 2.0 * sz * b0, b0 * b0 - a0 * cc
    disc = beta * beta - 4.0 * alpha * gamma
    if abs(alpha) < 1e-12 or (alpha < 0.0 and disc < 0.0):
        if abs(alpha) < 1e-12:  # a degenerate quadratic: trace every row
            _emit_goal_rows(col, 0, hgt - 1, scene, optics, work, -1)
        return
    root = math.sqrt(max(disc, 0.0))
    y_a, y_b = (-beta - root) / (2.0 * alpha), (-beta + root) / (2.0 * alpha)
    lo, hi = min(y_a, y_b), max(y_a, y_b)
    # Both hits of a ray lie on the side of the camera that ray . centre says: keep the rays with it > 0.
    keep_lo, keep_hi = -math.inf, math.inf
    if sz > 0.0:
        keep_lo = -b0 / sz
    elif sz < 0.0:
        keep_hi = -b0 / sz
    elif b0 <= 0.0:
        return
    below = b0 * b0 - a0 * (sf * sf + sl * sl + (mount_h + sz) ** 2 - rad * rad)  # > 0: reaches below the floor
    t_floor = (b0 - math.sqrt(max(below, 0.0))) / a0
    if below > 0.0 and t_floor > NEAR:
        keep_lo = max(keep_lo, -mount_h / t_floor)
    exact = not (below > 0.0 and t_floor <= NEAR)  # else the sphere's floor disk reaches under the camera
    half = math.sqrt(max(rad * rad - (sf * sf + sl * sl - b0 * b0 / a0), 0.0) / a0)
    depths = SphereDepths(b0 / a0 - half, b0 / a0 + half, exact)
    last = -1
    if alpha < 0.0:  # one range of rays, [lo, hi]
        last = _emit_goal_span(col, max(lo, keep_lo), min(hi, keep_hi), depths, scene, optics, work, last)
    else:  # all rays, or those above hi and below lo; the upper ones first (rows grow downwards)
        up, down = (hi, lo) if disc > 0.0 else (-math.inf, math.inf)
        last = _emit_goal_span(col, max(up, keep_lo), keep_hi, depths, scene, optics, work, last)
        if disc > 0.0:
            _emit_goal_span(col, keep_lo, min(down, keep_hi), depths, scene, optics, work, last)


@kernel(fastmath=True, nrt=False, inline=True)
def _emit_goal_span(
    col: GoalColumn,
    y_lo: float,
    y_hi: float,
    depths: SphereDepths,
    scene: Scene,
    optics: Optics,
    work: Workspace,
    last: int,
) -> int:
    """Goal-layer events for the rows whose rays, with Y in [y_lo, y_hi], meet the sphere in front. A
    surface hides them where it lies wholly in front of the sphere's depths [near, far]; rows are traced
    one by one only where a surface cuts through those depths (or ``depths.exact`` is false)."""
    tv, pieces, inv_depth, events = optics.tan_half_vfov, work.pieces, work.hits.inv_depth, work.events
    s0, s1 = row_span(y_lo / tv, y_hi / tv, optics.row_heights.shape[0])
    if s0 > s1:
        return last
    if not depths.exact:
        return _emit_goal_rows(col, s0, s1, scene, optics, work, last)
    row = s0
    for p in range(col.n_pieces):
        p0, p1, j = pieces.first[p], pieces.last[p], pieces.hit[p]
        if p1 < row or inv_depth[col.c, j] * depths.far <= 1.0:
            continue  # above the rows left, or wholly behind the sphere
        if p0 > s1:
            break
        first, final = max(p0, row), min(p1, s1)
        if first > row:
            last = _emit_run(events, col.c, row, first - 1, last)
        if depths.near <= 0.0 or pieces.exit_w[j] * depths.near < 1.0:  # the surface cuts through the sphere
            last = _emit_goal_rows(col, first, final, scene, optics, work, last)
        row = final + 1
    if row <= s1:
        last = _emit_run(events, col.c, row, s1, last)
    return last
