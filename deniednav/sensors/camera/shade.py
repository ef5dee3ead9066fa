"""Phase 2b, shade: each visible run of a column becomes row events in its material's colours.

A run shows its side face, plus the plain shaded top or bottom face beside it. Material patterns are cut into
runs too: lines along a face (joints, planks) are constant in a column; lines across it (mortar between
courses) are a pixel or two high and are kept as single pixels, written after the sweep.
"""

from __future__ import annotations

import math

import numpy as np

from deniednav.jit import kernel
from deniednav.sensors.camera.bundles import Events, Face, Frames, Look, Scene, View, Workspace
from deniednav.sensors.camera.config import (
    AMBIENT,
    DIFFUSE,
    FALLOFF,
    LIGHT_X,
    LIGHT_Y,
    LIGHT_Z,
    MIN_DISTANCE_SHADE,
    Optics,
    Palette,
)
from deniednav.sensors.camera.events import emit
from deniednav.sensors.camera.goal import emit_goal, goal_sphere
from deniednav.sensors.camera.pieces import row_span, visible_pieces


@kernel(fastmath=True, nrt=False)
def shade_columns(
    scene: Scene, view: View, goal_x: float, goal_y: float, optics: Optics, palette: Palette, work: Workspace
) -> tuple[int, int]:
    """Turn each column's hits and the goal sphere into row events (and mortar line pixels); returns the
    columns the goal may be in."""
    hits, pieces, events = work.hits, work.pieces, work.events
    inv_tv, hgt, wid = 1.0 / optics.tan_half_vfov, optics.row_heights.shape[0], optics.slopes.shape[0]
    sphere, g0, g1 = goal_sphere(view, goal_x, goal_y, optics)
    for c in range(wid):
        n_pc = visible_pieces(c, scene, view, optics, hits, work.frames, pieces)
        last = -1
        for p in range(n_pc):
            r0, r1, j = pieces.first[p], pieces.last[p], pieces.hit[p]
            t = 1.0 / hits.inv_depth[c, j]
            look = appearance(hits.obj[c, j], t, optics.slopes[c], scene, work.frames, view, optics.column_slope)
            last = emit_piece(c, r0, r1, t, hits.inv_depth[c, j] * inv_tv, look, optics, palette, events, last)
            if r1 + 1 < hgt and (p + 1 == n_pc or pieces.first[p + 1] != r1 + 1):
                last = emit(events, c, r1 + 1, 0, last)  # back to floor or background
        if g0 <= c <= g1:
            emit_goal(c, sphere, n_pc, scene, optics, work)
    return g0, g1


@kernel(fastmath=True, nrt=False, inline=True)
def appearance(o: int, t: float, k: float, scene: Scene, frames: Frames, view: View, pw: float) -> Look:
    """Surface coordinate, one column's footprint along it, lighting, heights and material of a hit."""
    segs, circs, n_seg = scene.segments, scene.circles, scene.segments.shape[0]
    if o < n_seg:
        den = frames.normal_f[o] + k * frames.normal_l[o]  # ray . normal (< 0)
        u = min(max(frames.u_origin[o] + t * (frames.tangent_f[o] + k * frames.tangent_l[o]), 0.0), frames.length[o])
        light = AMBIENT + DIFFUSE * max(segs[o, 4] * LIGHT_X + segs[o, 5] * LIGHT_Y, 0.0)
        return Look(u, t * pw / -den, light, segs[o, 6], segs[o, 7], scene.segment_material[o])
    q = o - n_seg
    r = circs[q, 2]
    pf, pl = (t - frames.forward[q]) / r, (t * k - frames.left[q]) / r  # outward normal at the hit, camera frame
    nx, ny = pf * view.fx - pl * view.fy, pf * view.fy + pl * view.fx
    light = AMBIENT + DIFFUSE * max(nx * LIGHT_X + ny * LIGHT_Y, 0.0)
    u = r * (math.atan2(ny, nx) + math.pi)
    return Look(u, t * pw / max(-(pf + k * pl), 0.05), light, circs[q, 3], circs[q, 4], scene.circle_material[q])


@kernel(fastmath=True, nrt=False, inline=True)
def packed(rgb: np.ndarray, m: int, shade: float) -> int:
    """Material ``m``'s colour in ``rgb`` (M, 3) times ``shade``, packed as opaque 0xFFBBGGRR."""
    s = int(shade * 256.0)
    red = min(rgb[m, 0] * s >> 8, 255)
    green = min(rgb[m, 1] * s >> 8, 255)
    blue = min(rgb[m, 2] * s >> 8, 255)
    return red | green << 8 | blue << 16 | 255 << 24


@kernel(fastmath=True, nrt=False)
def _on_line(q: float, w: float) -> bool:
    """Whether coordinate ``q`` (in periods) lies within ``w`` periods of an integer."""
    f = q - math.floor(q)
    return f < w or f > 1.0 - w


@kernel(fastmath=True, nrt=False, inline=True)
def emit_piece(
    c: int,
    r0: int,
    r1: int,
    t: float,
    inv: float,
    look: Look,
    optics: Optics,
    palette: Palette,
    events: Events,
    last: int,
) -> int:
    """Emit rows r0..r1 of one hit at depth ``t``: its side face, and the plain shaded top or bottom face beside
    it. ``inv`` = 1 / (t tan(vfov / 2)): image height y per metre of height at that depth."""
    m, mount_h, z0, z1 = look.material, optics.mount_height, look.z0, look.z1
    hgt = optics.row_heights.shape[0]
    rs = 0.5 * hgt * inv  # rows per metre of height
    inv_step = palette.inv_period_z[m] * t * optics.tan_half_vfov * (2.0 / hgt)  # courses per row
    face = Face(rs, inv_step, 0.5 * hgt - 0.5 + mount_h * rs)
    fade = max(1.0 - FALLOFF * t, MIN_DISTANCE_SHADE)
    shade = look.light * fade
    if z0 <= mount_h <= z1:  # no top or bottom face in view: all rows are the side face
        return emit_face(c, r0, r1, face, look, shade, palette, events, last)
    ft, fb = row_span((z0 - mount_h) * inv, (z1 - mount_h) * inv, hgt)
    if r0 >= ft and r1 <= fb:
        return emit_face(c, r0, r1, face, look, shade, palette, events, last)
    cap = packed(palette.base, m, (AMBIENT + (DIFFUSE * LIGHT_Z if z1 < mount_h else 0.0)) * fade)
    if r0 < ft:
        last = emit(events, c, r0, cap, last)
    ft, fb = max(ft, r0), min(fb, r1)
    if ft <= fb:
        last = emit_face(c, ft, fb, face, look, shade, palette, events, last)
    if r1 > fb:
        last = emit(events, c, max(r0, fb + 1), cap, last)
    return last


@kernel(fastmath=True, nrt=False, inline=True)
def emit_face(
    c: int, r0: int, r1: int, face: Face, look: Look, shade: float, palette: Palette, events: Events, last: int
) -> int:
    """Emit rows r0..r1 of a side face (``face`` maps its heights to rows).

    Lines along the face (joints, planks) are constant in a column. Lines across it (mortar between courses)
    are a pixel or two high: they go to ``events.lines`` (pixel offset << 32 | colour) to be written after the
    sweep, sparing two events each; a course changes colour only where a joint lies on every other course.
    Lines closer than three pixels are left out rather than aliased."""
    m, u, du = look.material, look.u, look.du
    rs, inv_step, row_z0 = face.rows_per_metre, face.courses_per_row, face.row_of_floor
    pu, pz, hw = palette.period_u[m], palette.period_z[m], palette.half_width[m]
    grain, inv_pu = palette.grain[m], palette.inv_period_u[m]
    if grain != 0.0:
        shade *= 1.0 + grain * (u * 7.0 - math.floor(u * 7.0) - 0.5)  # a saw tooth along the face
    base = line = packed(palette.base, m, shade)
    step = pz * rs  # rows per course
    if pu > 3.0 * du or step >= 3.0:
        line = packed(palette.line, m, shade)
    course_even = course_odd = base
    if pu > 3.0 * du:
        w, q = max(hw, 0.5 * du) * inv_pu, u * inv_pu
        if _on_line(q, w):
            course_even = line
        if _on_line(q + palette.stagger[m], w):
            course_odd = line
    if not step >= 3.0:  # courses too thin to show: so are joints that alternate between them
        return emit(events, c, r0, course_even if course_even == course_odd else base, last)
    half = max(hw * rs, 0.5)  # half width of a line across the face [rows]
    k = math.floor((row_z0 - r0 + half) * inv_step)  # the first line whose rows reach r0 ...
    k_last = math.ceil((row_z0 - r1 - half) * inv_step)  # ... and the last one reaching r1
    last = emit(events, c, r0, course_odd if int(k) & 1 else course_even, last)
    lines, n, row_bytes = events.lines, events.line_count[0], 3 * (events.packed.shape[1] // 2)
    line, joints = line & 0xFFFFFF, course_even != course_odd
    centre = row_z0 - k * step
    for i in range(int(k - k_last) + 1):
        top, bottom = max(int(math.ceil(centre - half)), r0), min(int(math.floor(centre + half)), r1)
        for r in range(top, bottom + 1):
            lines[n] = (r * row_bytes + 3 * c) << 32 | line
            n += 1
        if joints and bottom < r1:  # the course below starts
            last = emit(events, c, bottom + 1, course_even if int(k - i) & 1 else course_odd, last)
        centre += step
    events.line_count[0] = n
    return last
