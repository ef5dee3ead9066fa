"""The forward camera: a column ray caster that draws every obstacle over its height range (SPEC 3.2, 1.4).

Every obstacle is a vertical extrusion, so one ray per image column, cast in the floor plane, finds all that
column can see: each front-facing box edge or circle the ray crosses covers one run of rows (its side face,
plus its top or bottom face when the camera is above or below the obstacle). Taken near to far, each hit
keeps the rows no nearer hit covers (a 2 m wall shows above a 1 m wall in front of it; the table top floats
above the floor with its legs below). The goal sphere, the only surface that is not an extrusion, is cut
into row runs per column from a quadratic and depth tested against those runs and the floor.

The work per image, one kernel call for the whole batch, single-threaded:

1. Collect: obstacles outer, only the columns inside each one's projected interval inner (back faces
   culled, edges clipped at the near plane); hits go into a fixed per-column list sorted by inverse depth.
2. Shade columns: each column's visible runs become row events ("from row r on, column c shows colour v",
   or floor / background); material patterns are cut into runs too (mortar lines are a pixel or two high and
   are kept as single pixels instead).
3. Sweep: rows top to bottom; apply the row's events to the current row, then one vectorised select per row
   writes it, taking the floor / background grey of that row where no surface is open. Cost grows with what
   is in view (columns x visible runs), not with pixels x obstacles.

Conventions: column 0 is the image's left, i.e. the robot's left (+y in the robot frame); row 0 is the top.
The output is RGB (the reference delivered BGR). The ray of column ``c`` is ``(1, k_c)`` in the camera frame
(forward, left), so the ray parameter is the perpendicular depth. The light travels along
``LIGHT_DIRECTION`` (the Gazebo sun convention: downwards).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from deniednav.jit import kernel
from deniednav.sim.geometry import Geometry
from deniednav.sim.maps import MATERIALS

#: Direction the single directional light travels in (world frame, not normalised; downwards).
LIGHT_DIRECTION = (-0.5, 0.5, -1.0)
AMBIENT = 0.6
DIFFUSE = 0.45
#: Distance shading: brightness is scaled by ``max(1 - FALLOFF * depth, MIN_DISTANCE_SHADE)``.
FALLOFF = 0.03
MIN_DISTANCE_SHADE = 0.5
FLOOR_GREY = 0.55
BACKGROUND_GREY = 0.7
GOAL_RGB = (255, 0, 255)
#: Hits per column kept (nearest first); a map where a ray crosses more front faces drops the farthest.
MAX_HITS = 32
#: Near clipping distance in front of the camera [m].
NEAR = 1e-3

# Per material of deniednav.sim.maps.MATERIALS: base RGB and line RGB (0..255; lines are mortar, grout and
# plank joints), then the pattern: line period along the surface (u) [m], line period in height (z) [m], line
# half width [m], stagger of the u lines on odd courses [periods], grain (brightness ripple along u).
# No colour has a low green with high red and blue: that is reserved for the goal.
_MATERIAL_TABLE = {
    "wood": ((143, 94, 54, 115, 74, 41), (0.30, 0.0, 0.006, 0.0, 0.08)),
    "tiles": ((209, 209, 201, 143, 143, 140), (0.25, 0.25, 0.008, 0.0, 0.0)),
    "bricks": ((158, 66, 43, 189, 179, 163), (0.30, 0.12, 0.009, 0.5, 0.0)),
    "red": ((204, 18, 13, 204, 18, 13), (0.0, 0.0, 0.0, 0.0, 0.0)),
    "grey": ((140, 140, 145, 140, 140, 145), (0.0, 0.0, 0.0, 0.0, 0.0)),
}
MATERIAL_COLOURS = np.array([_MATERIAL_TABLE[m][0] for m in MATERIALS], dtype=np.int64)
MATERIAL_PATTERNS = np.array([_MATERIAL_TABLE[m][1] for m in MATERIALS], dtype=np.float64)
# The kernel's copy: the periods' inverses appended (0 for no lines).
_PATTERNS = np.c_[MATERIAL_PATTERNS, [[1 / p if p else 0.0 for p in row[:2]] for row in MATERIAL_PATTERNS]]
for _table in (MATERIAL_COLOURS, MATERIAL_PATTERNS, _PATTERNS):
    _table.setflags(write=False)


@dataclass(frozen=True)
class CameraConfig:
    """The camera's image size, optics and mounting, and the goal marker it alone sees."""

    height: int = 160
    """Image rows [px]."""
    width: int = 160
    """Image columns [px]."""
    hfov: float = 1.92
    """Horizontal field of view [rad] (110 deg)."""
    vfov: float = 2 * math.atan(math.tan(1.92 / 2) * 256 / 512)
    """Vertical field of view [rad] (about 71 deg: a 512 x 256 sensor with the default hfov)."""
    mount_height: float = 0.32
    """Height of the optical centre above the floor [m]."""
    mount_offset: float = 0.025
    """Optical centre ahead of the robot's reference point [m]."""
    goal_radius: float = 0.3
    """Radius of the magenta goal sphere [m]."""
    goal_height: float = 0.25
    """Height of the goal sphere's centre above the goal point [m]."""
    max_depth: float = 30.0
    """Obstacles farther than this are not drawn; the floor's shading stops darkening here [m]."""

    def __post_init__(self) -> None:
        for name in ("height", "width"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 8:
                raise ValueError(f"CameraConfig.{name} must be an integer >= 8 [px], got {value!r}")
        for name in ("hfov", "vfov"):
            value = getattr(self, name)
            if not (0.0 < value < math.pi):
                raise ValueError(f"CameraConfig.{name} must be in (0, pi) rad, got {value!r}")
        for name in ("mount_height", "goal_radius", "max_depth"):
            value = getattr(self, name)
            if not (0.0 < value < math.inf):
                raise ValueError(f"CameraConfig.{name} must be positive and finite [m], got {value!r}")
        for name in ("mount_offset", "goal_height"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"CameraConfig.{name} must be finite [m], got {value!r}")


def render_camera(
    geometry: Geometry, poses: np.ndarray, goals: np.ndarray, config: CameraConfig, out: np.ndarray | None = None
) -> np.ndarray:
    """Render one RGB image per robot.

    ``geometry`` is the full map (every height: the camera sees all obstacles). ``poses`` (N, 3) holds
    ``x, y, yaw`` of each robot's reference point [m, rad], ``goals`` (N, 2) each goal point [m]. Returns
    ``out`` (allocated when ``None``), shape (N, height, width, 3), uint8 RGB; deterministic.
    """
    poses = np.ascontiguousarray(poses, dtype=np.float64)
    goals = np.ascontiguousarray(goals, dtype=np.float64)
    if poses.ndim != 2 or poses.shape[1] != 3:
        raise ValueError(f"poses must have shape (N, 3) (x, y, yaw), got {poses.shape}")
    if goals.shape != (poses.shape[0], 2):
        raise ValueError(f"goals must have shape ({poses.shape[0]}, 2) (x, y), got {goals.shape}")
    if len(geometry.segments) != 4 * len(geometry.boxes):
        raise ValueError("geometry.segments must hold the four edges of each box, in box order (compile_map)")
    shape = (poses.shape[0], config.height, config.width, 3)
    if out is None:
        out = np.empty(shape, dtype=np.uint8)
    elif out.shape != shape or out.dtype != np.uint8 or not out.flags.c_contiguous:
        raise ValueError(f"out must be a C-contiguous uint8 array of shape {shape}, got {out.dtype} {out.shape}")
    kcol, yrow, grey = _tables(config)
    optics = np.array([config.mount_height, config.mount_offset, math.tan(config.vfov / 2),
                       2 * math.tan(config.hfov / 2) / config.width, config.goal_radius, config.goal_height,
                       config.max_depth])  # fmt: skip
    _render(
        geometry.segments, geometry.segment_material, geometry.circles, geometry.circle_material, poses, goals,
        optics, kcol, yrow, grey, MATERIAL_COLOURS, _PATTERNS,
        _workspace(len(geometry.segments) + len(geometry.circles), config.height, config.width), out,
    )  # fmt: skip
    return out


@lru_cache(maxsize=8)
def _workspace(n_objects: int, hgt: int, wid: int) -> tuple[np.ndarray, ...]:
    """Scratch arrays of the kernel: per-column hit lists (count, depth, object), per-object camera-frame data,
    one column's row runs, exit depths, the row event lists, the current row, goal state per column and the
    mortar line pixels. Reused between calls: the kernel holds the GIL, so no two calls run at once."""
    return (
        np.zeros(wid, np.int64), np.empty((wid, MAX_HITS)), np.empty((wid, MAX_HITS), np.int64),
        np.empty((n_objects, 7)), np.empty((5, hgt + 1), np.int64),
        np.empty(MAX_HITS), np.zeros(hgt, np.int64), np.empty((hgt, 2 * wid), np.int64),
        np.zeros((2, 3 * wid), np.uint8), np.zeros((2, wid), np.int64), np.zeros(wid * hgt + 1, np.int64),
    )  # fmt: skip


@lru_cache(maxsize=16)
def _tables(config: CameraConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-column ray slopes, per-row normalised image heights and per-row floor / background grey."""
    w, h = config.width, config.height
    x_ndc = (np.arange(w) + 0.5) / w * 2 - 1
    kcol = -x_ndc * math.tan(config.hfov / 2)
    yrow = 1 - (np.arange(h) + 0.5) / h * 2
    light = -np.array(LIGHT_DIRECTION) / np.linalg.norm(LIGHT_DIRECTION)
    with np.errstate(divide="ignore"):
        depth = np.where(yrow < 0, -config.mount_height / (yrow * math.tan(config.vfov / 2)), np.inf)
    depth = np.minimum(depth, config.max_depth)
    floor = FLOOR_GREY * (AMBIENT + DIFFUSE * max(light[2], 0.0)) * np.maximum(1 - FALLOFF * depth, MIN_DISTANCE_SHADE)
    grey = np.where(yrow < 0, floor, BACKGROUND_GREY)
    grey = np.clip(np.round(grey * 255), 0, 255).astype(np.uint8)
    for a in (kcol, yrow, grey):
        a.setflags(write=False)
    return kcol, yrow, grey


_NORM = math.sqrt(sum(v * v for v in LIGHT_DIRECTION))
_LX, _LY, _LZ = (-v / _NORM for v in LIGHT_DIRECTION)  # unit vector towards the light
# Kernels: no NRT (they allocate nothing; the caller passes the workspace). Helpers that take arrays and run per
# column or per hit are inlined into their caller (measured faster).
# An event packs column << 40 | value; a value is 0xFFBBGGRR for a surface, 0 for floor / background, or has
# _GOAL_EVENT set for the goal layer (bit 0: on or off).
_GOAL_EVENT = 1 << 32
_VALUE_MASK = (1 << 40) - 1


@kernel(fastmath=True, nrt=False)
def _render(
    segs: np.ndarray, seg_mat: np.ndarray, circs: np.ndarray, circ_mat: np.ndarray, poses: np.ndarray,
    goals: np.ndarray, optics: np.ndarray, kcol: np.ndarray, yrow: np.ndarray, grey: np.ndarray,
    colours: np.ndarray, patterns: np.ndarray, work: tuple[np.ndarray, ...], out: np.ndarray,
) -> None:  # fmt: skip
    """Render ``out[i]`` for each pose: collect hits, turn columns into row events, sweep the rows."""
    cnt, col_w, col_o, objs, scratch, w_out, counts, events, rows, state, lines = work
    for i in range(out.shape[0]):
        fx, fy = math.cos(poses[i, 2]), math.sin(poses[i, 2])
        cam = (poses[i, 0] + optics[1] * fx, poses[i, 1] + optics[1] * fy, fx, fy)
        cnt[:] = 0
        _collect_segments(segs, cam, optics, kcol, objs, cnt, col_w, col_o)
        _collect_circles(circs, segs.shape[0], cam, optics, kcol, objs, cnt, col_w, col_o)
        counts[:] = 0
        lines[0] = 0
        g0, g1 = _shade_columns(
            segs, seg_mat, circs, circ_mat, cam, goals[i, 0], goals[i, 1], optics, kcol, yrow, colours, patterns,
            cnt, col_w, col_o, objs, scratch, w_out, counts, events, lines,
        )  # fmt: skip
        flat = out[i].reshape(-1)
        _sweep(flat, counts, events, grey, rows, state, g0, g1)
        for j in range(1, lines[0] + 1):
            p, v = lines[j] >> 32, lines[j]
            if not (flat[p] == 255 and flat[p + 1] == 0 and flat[p + 2] == 255):  # unless the goal is in front
                flat[p], flat[p + 1], flat[p + 2] = v & 255, (v >> 8) & 255, (v >> 16) & 255


@kernel(fastmath=True, nrt=False)
def _column_of(k: float, pw: float, wid: int) -> float:
    """Fractional column whose ray has slope ``k`` (left per forward)."""
    return 0.5 * wid - 0.5 - k / pw


@kernel(fastmath=True, nrt=False)
def _circle_columns(f: float, lat: float, r: float, pw: float, wid: int) -> tuple[int, int]:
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
    c0 = int(math.ceil(max(_column_of(k_hi, pw, wid), -1.0)))
    c1 = int(math.floor(min(_column_of(k_lo, pw, wid), float(wid))))
    return max(c0, 0), min(c1, wid - 1)


@kernel(fastmath=True, nrt=False, inline=True)
def _insert(c: int, w: float, o: int, cnt: np.ndarray, col_w: np.ndarray, col_o: np.ndarray) -> None:
    """Insert a hit (inverse depth, object) into column ``c``'s list, nearest first; a full list drops the
    farthest. (Inverse depths spare a division per hit: rows scale with 1 / depth.)"""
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
def _collect_segments(
    segs: np.ndarray, cam: tuple[float, float, float, float], optics: np.ndarray, kcol: np.ndarray,
    objs: np.ndarray, cnt: np.ndarray, col_w: np.ndarray, col_o: np.ndarray,
) -> None:  # fmt: skip
    """Add every front-facing box edge's hit in every column it covers; keep its camera-frame data in objs.

    A camera inside the footprint of a box wholly below or above it (a robot over a low shelf board) sees no
    edge from the front; every column then gets a hit at the near plane, whose top or bottom face reaches to
    where the ray leaves the box."""
    cx, cy, fx, fy = cam
    mount_h, pw, w_min, wid = optics[0], optics[3], 1.0 / optics[6], kcol.shape[0]
    behind = 0
    for s in range(segs.shape[0]):
        ax, ay, nx, ny = segs[s, 0] - cx, segs[s, 1] - cy, segs[s, 4], segs[s, 5]
        dist = ax * nx + ay * ny
        behind = (behind if s % 4 else 0) + (dist >= 0.0)
        if behind == 4 and (segs[s, 6] > mount_h or segs[s, 7] < mount_h):
            objs[s - 3, 0], objs[s - 3, 1], objs[s - 3, 2], objs[s - 3, 3] = -NEAR, -1.0, 0.0, 0.0
            objs[s - 3, 4], objs[s - 3, 5], objs[s - 3, 6] = 0.0, 0.0, 0.0
            for c in range(wid):
                _insert(c, 1.0 / NEAR, s - 3, cnt, col_w, col_o)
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
        ca, cb = _column_of(la / fa, pw, wid), _column_of(lb / fb, pw, wid)
        c0 = max(int(math.ceil(max(min(ca, cb), -1.0))), 0)
        c1 = min(int(math.floor(min(max(ca, cb), float(wid)))), wid - 1)
        if c0 > c1:
            continue
        nf, nl = nx * fx + ny * fy, ny * fx - nx * fy
        ex, ey = -ny, nx  # the unit tangent, a to b (the edges run counter-clockwise)
        length = (bx - ax) * ex + (by - ay) * ey
        objs[s, 0], objs[s, 1], objs[s, 2], objs[s, 3] = dist, nf, nl, -(ax * ex + ay * ey)
        objs[s, 4], objs[s, 5], objs[s, 6] = ex * fx + ey * fy, ey * fx - ex * fy, length
        inv_dist = 1.0 / dist
        for c in range(c0, c1 + 1):
            w = (nf + kcol[c] * nl) * inv_dist  # 1 / depth; <= 0 for grazing rays
            if w >= w_min and w < 1.0 / NEAR:
                _insert(c, w, s, cnt, col_w, col_o)


@kernel(fastmath=True, nrt=False, inline=True)
def _collect_circles(
    circs: np.ndarray, n_seg: int, cam: tuple[float, float, float, float], optics: np.ndarray, kcol: np.ndarray,
    objs: np.ndarray, cnt: np.ndarray, col_w: np.ndarray, col_o: np.ndarray,
) -> None:  # fmt: skip
    """Add every cylinder's nearest hit in every column it covers; keep its camera-frame centre in objs."""
    cx, cy, fx, fy = cam
    for q in range(circs.shape[0]):
        ox, oy, r = circs[q, 0] - cx, circs[q, 1] - cy, circs[q, 2]
        f, lat = ox * fx + oy * fy, oy * fx - ox * fy
        cc = f * f + lat * lat - r * r
        if cc <= 0.0:
            continue  # camera inside the cylinder
        objs[n_seg + q, 0], objs[n_seg + q, 1], objs[n_seg + q, 2] = f, lat, cc
        c0, c1 = _circle_columns(f, lat, r, optics[3], kcol.shape[0])
        inv_cc, w_min = 1.0 / cc, 1.0 / optics[6]
        for c in range(c0, c1 + 1):
            k = kcol[c]
            a, b = 1.0 + k * k, f + k * lat
            disc = b * b - a * cc
            if disc >= 0.0:
                w = (b + math.sqrt(disc)) * inv_cc  # 1 / the nearer root: the roots multiply to cc / a
                if w >= w_min and w < 1.0 / NEAR:
                    _insert(c, w, n_seg + q, cnt, col_w, col_o)


@kernel(fastmath=True, nrt=False)
def _shade_columns(
    segs: np.ndarray, seg_mat: np.ndarray, circs: np.ndarray, circ_mat: np.ndarray,
    cam: tuple[float, float, float, float], goal_x: float, goal_y: float, optics: np.ndarray, kcol: np.ndarray,
    yrow: np.ndarray, colours: np.ndarray, patterns: np.ndarray, cnt: np.ndarray, col_w: np.ndarray,
    col_o: np.ndarray, objs: np.ndarray, scratch: np.ndarray, w_out: np.ndarray, counts: np.ndarray,
    events: np.ndarray, lines: np.ndarray,
) -> tuple[int, int]:  # fmt: skip
    """Turn each column's hits and the goal sphere into row events (and mortar line pixels); returns the
    columns the goal may be in."""
    cx, cy, fx, fy = cam
    mount_h, inv_tv, pw, g_rad = optics[0], 1.0 / optics[2], optics[3], optics[4]
    hgt, wid = yrow.shape[0], kcol.shape[0]
    gx, gy = goal_x - cx, goal_y - cy
    sphere = (gx * fx + gy * fy, gy * fx - gx * fy, optics[5] - mount_h, g_rad)  # camera frame: fwd, left, up
    g0, g1 = _circle_columns(sphere[0], sphere[1], g_rad, pw, wid)
    if sphere[0] ** 2 + sphere[1] ** 2 + sphere[2] ** 2 <= g_rad * g_rad:
        g1 = -1  # camera inside the sphere: nothing to draw
    for c in range(wid):
        n_pc = _visible_pieces(c, segs, circs, cam, optics, kcol, hgt, cnt, col_w, col_o, objs, scratch, w_out)
        last = -1
        for p in range(n_pc):
            r0, r1, j = scratch[2, p], scratch[3, p], scratch[4, p]
            t = 1.0 / col_w[c, j]
            u, du, light, z0, z1, m = _appearance(col_o[c, j], t, kcol[c], segs, seg_mat, circs, circ_mat, objs,
                                                  cam, pw)  # fmt: skip
            last = _emit_piece(c, r0, r1, t, col_w[c, j] * inv_tv, z0, z1, u, du, light, m, colours, patterns,
                               mount_h, optics[2], yrow, counts, events, lines, last)  # fmt: skip
            if r1 + 1 < hgt and (p + 1 == n_pc or scratch[2, p + 1] != r1 + 1):
                last = _emit(counts, events, c, r1 + 1, 0, last)  # back to floor or background
        if g0 <= c <= g1:
            _emit_goal(c, kcol[c], sphere, n_pc, scratch, col_w[c], col_o[c], w_out, segs, circs, optics, yrow,
                       counts, events)  # fmt: skip
    return g0, g1


@kernel(fastmath=True, nrt=False, inline=True)
def _heights(o: int, segs: np.ndarray, circs: np.ndarray) -> tuple[float, float]:
    """Height range of object ``o`` (a box edge, or a circle numbered after the edges)."""
    if o < segs.shape[0]:
        return segs[o, 6], segs[o, 7]
    return circs[o - segs.shape[0], 3], circs[o - segs.shape[0], 4]


@kernel(fastmath=True, nrt=False, inline=True)
def _appearance(
    o: int, t: float, k: float, segs: np.ndarray, seg_mat: np.ndarray, circs: np.ndarray, circ_mat: np.ndarray,
    objs: np.ndarray, cam: tuple[float, float, float, float], pw: float,
) -> tuple[float, float, float, float, float, int]:  # fmt: skip
    """Surface coordinate, one column's footprint along it, lighting, heights and material of a hit."""
    n_seg = segs.shape[0]
    if o < n_seg:
        den = objs[o, 1] + k * objs[o, 2]  # ray . normal (< 0)
        u = min(max(objs[o, 3] + t * (objs[o, 4] + k * objs[o, 5]), 0.0), objs[o, 6])
        light = AMBIENT + DIFFUSE * max(segs[o, 4] * _LX + segs[o, 5] * _LY, 0.0)
        return u, t * pw / -den, light, segs[o, 6], segs[o, 7], seg_mat[o]
    q = o - n_seg
    r = circs[q, 2]
    pf, pl = (t - objs[o, 0]) / r, (t * k - objs[o, 1]) / r  # outward normal at the hit, camera frame
    nx, ny = pf * cam[2] - pl * cam[3], pf * cam[3] + pl * cam[2]
    light = AMBIENT + DIFFUSE * max(nx * _LX + ny * _LY, 0.0)
    u = r * (math.atan2(ny, nx) + math.pi)
    return u, t * pw / max(-(pf + k * pl), 0.05), light, circs[q, 3], circs[q, 4], circ_mat[q]


@kernel(fastmath=True, nrt=False, inline=True)
def _box_exit(segs: np.ndarray, box: int, cx: float, cy: float, dx: float, dy: float, t_in: float) -> float:
    """Depth at which the ray ``cam + t d`` leaves the convex footprint of ``box`` (its four edges)."""
    t_out = math.inf
    for s in range(4 * box, 4 * box + 4):
        dn = dx * segs[s, 4] + dy * segs[s, 5]
        if dn > 1e-12:
            t_out = min(t_out, ((segs[s, 0] - cx) * segs[s, 4] + (segs[s, 1] - cy) * segs[s, 5]) / dn)
    return max(t_out, t_in)


@kernel(fastmath=True, nrt=False)
def _row_span(y_lo: float, y_hi: float, hgt: int) -> tuple[int, int]:
    """Rows whose centres lie in [y_lo, y_hi] (normalised image height, +1 at the top), clipped to the image."""
    top = int(math.ceil(max((1.0 - y_hi) * 0.5 * hgt - 0.5, -1.0)))
    bottom = int(math.floor(min((1.0 - y_lo) * 0.5 * hgt - 0.5, float(hgt))))
    return max(top, 0), min(bottom, hgt - 1)


@kernel(fastmath=True, nrt=False, inline=True)
def _cover(cover: np.ndarray, n: int, lo: int, hi: int) -> int:
    """Add rows [lo, hi] to the sorted disjoint intervals ``cover[0:2, :n]``; returns their new count."""
    q = 0
    while q < n and cover[1, q] < lo - 1:
        q += 1
    e = q
    while e < n and cover[0, e] <= hi + 1:
        lo, hi = min(lo, cover[0, e]), max(hi, cover[1, e])
        e += 1
    shift = 1 - (e - q)  # intervals [q, e) become one
    if shift > 0:
        for m in range(n - 1, q - 1, -1):
            cover[0, m + 1], cover[1, m + 1] = cover[0, m], cover[1, m]
    elif shift < 0:
        for m in range(e, n):
            cover[0, m + shift], cover[1, m + shift] = cover[0, m], cover[1, m]
    cover[0, q], cover[1, q] = lo, hi
    return n + shift


@kernel(fastmath=True, nrt=False, inline=True)
def _add_piece(pieces: np.ndarray, n: int, first: int, last: int, j: int) -> int:
    pieces[2, n], pieces[3, n], pieces[4, n] = first, last, j
    return n + 1


@kernel(fastmath=True, nrt=False, inline=True)
def _visible_pieces(
    c: int, segs: np.ndarray, circs: np.ndarray, cam: tuple[float, float, float, float], optics: np.ndarray,
    kcol: np.ndarray, hgt: int, cnt: np.ndarray, col_w: np.ndarray, col_o: np.ndarray, objs: np.ndarray,
    scratch: np.ndarray, w_out: np.ndarray,
) -> int:  # fmt: skip
    """Split column ``c`` into the row runs where each hit is the nearest surface: ``scratch[2:5, :count]`` =
    first row, last row, hit index; sorted by first row. Also fills ``w_out`` (1 / exit depth of each hit).

    Obstacles that span the camera's height all cover the horizon, so what they cover together is one run
    of rows (top, bottom) and each farther one can only add rows above or below it. An obstacle wholly above
    or below the camera (a table top) switches to general interval lists in ``scratch[0:2]``."""
    mount_h, inv_tv, k = optics[0], 1.0 / optics[2], kcol[c]
    n_pc, n_cov, top, bottom = 0, -1, hgt, -1  # n_cov < 0: still one run
    for j in range(cnt[c]):  # near to far
        w, o = col_w[c, j], col_o[c, j]
        z0, z1 = _heights(o, segs, circs)
        w_out[j] = w
        floating = z0 > mount_h or z1 < mount_h
        if floating:  # its top or bottom face is in view too, back to where the ray leaves it
            t = 1.0 / w
            if o < segs.shape[0]:
                t_exit = _box_exit(segs, o // 4, cam[0], cam[1], cam[2] - k * cam[3], cam[3] + k * cam[2], t)
            else:
                t_exit = 2.0 * (objs[o, 0] + k * objs[o, 1]) / (1.0 + k * k) - t
            w_out[j] = 1.0 / t_exit
        inv_in, inv_out = w * inv_tv, w_out[j] * inv_tv
        rt, rb = _row_span((z0 - mount_h) * (inv_out if z0 > mount_h else inv_in),
                           (z1 - mount_h) * (inv_out if z1 < mount_h else inv_in), hgt)  # fmt: skip
        if rt > rb:
            continue
        if n_cov < 0 and not floating:
            if top > bottom:
                n_pc, top, bottom = _add_piece(scratch, n_pc, rt, rb, j), rt, rb
            else:
                if rt < top:
                    n_pc, top = _add_piece(scratch, n_pc, rt, top - 1, j), rt
                if rb > bottom:
                    n_pc, bottom = _add_piece(scratch, n_pc, bottom + 1, rb, j), rb
            if top == 0 and bottom == hgt - 1:
                break  # the column is full: the rest is hidden
            continue
        if n_cov < 0:
            n_cov = 0
            if top <= bottom:
                scratch[0, 0], scratch[1, 0], n_cov = top, bottom, 1
        row = rt
        for q in range(n_cov):  # the parts of [rt, rb] no nearer hit covers
            if scratch[1, q] < row:
                continue
            if scratch[0, q] > rb:
                break
            if scratch[0, q] > row:
                n_pc = _add_piece(scratch, n_pc, row, scratch[0, q] - 1, j)
            row = scratch[1, q] + 1
        if row <= rb:
            n_pc = _add_piece(scratch, n_pc, row, rb, j)
        n_cov = _cover(scratch, n_cov, rt, rb)
        if n_cov == 1 and scratch[0, 0] == 0 and scratch[1, 0] == hgt - 1:
            break
    for p in range(1, n_pc):  # insertion sort by first row
        a, b, s = scratch[2, p], scratch[3, p], scratch[4, p]
        q = p
        while q > 0 and scratch[2, q - 1] > a:
            scratch[2, q], scratch[3, q], scratch[4, q] = scratch[2, q - 1], scratch[3, q - 1], scratch[4, q - 1]
            q -= 1
        scratch[2, q], scratch[3, q], scratch[4, q] = a, b, s
    return n_pc


@kernel(fastmath=True, nrt=False, inline=True)
def _emit(counts: np.ndarray, events: np.ndarray, c: int, r: int, value: int, last: int) -> int:
    """From row ``r`` on, column ``c`` shows ``value`` (0xFFBBGGRR, 0 for floor / background, or a goal-layer
    event). Rows must not decrease within a column and layer; a second event at the same row replaces the
    first. Returns r (the ``last`` of the next call)."""
    if r == last:
        events[r, counts[r] - 1] = c << 40 | value
    else:
        events[r, counts[r]] = c << 40 | value
        counts[r] += 1
    return r


@kernel(fastmath=True, nrt=False, inline=True)
def _packed(colours: np.ndarray, m: int, first: int, shade: float) -> int:
    """Material ``m``'s colour (columns first..first+2) times ``shade``, packed as opaque 0xFFBBGGRR."""
    s = int(shade * 256.0)
    red = min(colours[m, first] * s >> 8, 255)
    green = min(colours[m, first + 1] * s >> 8, 255)
    blue = min(colours[m, first + 2] * s >> 8, 255)
    return red | green << 8 | blue << 16 | 255 << 24


@kernel(fastmath=True, nrt=False)
def _on_line(q: float, w: float) -> bool:
    """Whether coordinate ``q`` (in periods) lies within ``w`` periods of an integer."""
    f = q - math.floor(q)
    return f < w or f > 1.0 - w


@kernel(fastmath=True, nrt=False, inline=True)
def _emit_piece(
    c: int, r0: int, r1: int, t: float, inv: float, z0: float, z1: float, u: float, du: float, light: float,
    m: int, colours: np.ndarray, patterns: np.ndarray, mount_h: float, tv: float, yrow: np.ndarray,
    counts: np.ndarray, events: np.ndarray, lines: np.ndarray, last: int,
) -> int:  # fmt: skip
    """Emit rows r0..r1 of one hit at depth ``t``: its side face, and the plain shaded top or bottom face beside
    it. ``inv`` = 1 / (t tan(vfov / 2)): image height y per metre of height at that depth."""
    hgt = yrow.shape[0]
    rs = 0.5 * hgt * inv  # rows per metre of height
    inv_step = patterns[m, 6] * t * tv * (2.0 / hgt)  # courses per row
    row_z0 = 0.5 * hgt - 0.5 + mount_h * rs  # (fractional) row of height 0
    fade = max(1.0 - FALLOFF * t, MIN_DISTANCE_SHADE)
    if z0 <= mount_h <= z1:  # no top or bottom face in view: all rows are the side face
        return _emit_face(c, r0, r1, rs, inv_step, row_z0, u, du, light * fade, m, colours, patterns, counts, events,
                          lines, last)  # fmt: skip
    ft, fb = _row_span((z0 - mount_h) * inv, (z1 - mount_h) * inv, hgt)
    if r0 >= ft and r1 <= fb:
        return _emit_face(c, r0, r1, rs, inv_step, row_z0, u, du, light * fade, m, colours, patterns, counts, events,
                          lines, last)  # fmt: skip
    cap = _packed(colours, m, 0, (AMBIENT + (DIFFUSE * _LZ if z1 < mount_h else 0.0)) * fade)
    if r0 < ft:
        last = _emit(counts, events, c, r0, cap, last)
    ft, fb = max(ft, r0), min(fb, r1)
    if ft <= fb:
        last = _emit_face(c, ft, fb, rs, inv_step, row_z0, u, du, light * fade, m, colours, patterns, counts, events,
                          lines, last)  # fmt: skip
    if r1 > fb:
        last = _emit(counts, events, c, max(r0, fb + 1), cap, last)
    return last


@kernel(fastmath=True, nrt=False, inline=True)
def _emit_face(
    c: int, r0: int, r1: int, rs: float, inv_step: float, row_z0: float, u: float, du: float, shade: float,
    m: int, colours: np.ndarray, patterns: np.ndarray, counts: np.ndarray, events: np.ndarray, lines: np.ndarray,
    last: int,
) -> int:  # fmt: skip
    """Emit rows r0..r1 of a side face whose height z lies at row ``row_z0 - z rs``.

    Lines along the face (joints, planks) are constant in a column. Lines across it (mortar between courses)
    are a pixel or two high: they go to ``lines`` (count in lines[0]; pixel offset << 32 | colour) to be
    written after the sweep, sparing two events each; a course changes colour only where a joint lies on
    every other course. Lines closer than three pixels are left out rather than aliased."""
    pu, pz, hw, grain, inv_pu = patterns[m, 0], patterns[m, 1], patterns[m, 2], patterns[m, 4], patterns[m, 5]
    if grain != 0.0:
        shade *= 1.0 + grain * (u * 7.0 - math.floor(u * 7.0) - 0.5)  # a saw tooth along the face
    base = line = _packed(colours, m, 0, shade)
    step = pz * rs  # rows per course
    if pu > 3.0 * du or step >= 3.0:
        line = _packed(colours, m, 3, shade)
    course_even = course_odd = base
    if pu > 3.0 * du:
        w, q = max(hw, 0.5 * du) * inv_pu, u * inv_pu
        if _on_line(q, w):
            course_even = line
        if _on_line(q + patterns[m, 3], w):
            course_odd = line
    if not step >= 3.0:  # courses too thin to show: so are joints that alternate between them
        return _emit(counts, events, c, r0, course_even if course_even == course_odd else base, last)
    half = max(hw * rs, 0.5)  # half width of a line across the face [rows]
    k = math.floor((row_z0 - r0 + half) * inv_step)  # the first line whose rows reach r0 ...
    k_last = math.ceil((row_z0 - r1 - half) * inv_step)  # ... and the last one reaching r1
    last = _emit(counts, events, c, r0, course_odd if int(k) & 1 else course_even, last)
    n, row_bytes, line, joints = lines[0], 3 * (events.shape[1] // 2), line & 0xFFFFFF, course_even != course_odd
    centre = row_z0 - k * step
    for i in range(int(k - k_last) + 1):
        top, bottom = max(int(math.ceil(centre - half)), r0), min(int(math.floor(centre + half)), r1)
        for r in range(top, bottom + 1):
            n += 1
            lines[n] = (r * row_bytes + 3 * c) << 32 | line
        if joints and bottom < r1:  # the course below starts
            last = _emit(counts, events, c, bottom + 1, course_even if int(k - i) & 1 else course_odd, last)
        centre += step
    lines[0] = n
    return last


@kernel(fastmath=True, nrt=False)
def _sweep(
    flat: np.ndarray, counts: np.ndarray, events: np.ndarray, grey: np.ndarray, rows: np.ndarray, state: np.ndarray,
    g0: int, g1: int,
) -> None:  # fmt: skip
    """Write the image row by row: apply the row's events to the current row, then pick per byte the open
    surface or the floor / background grey (a branch-free select that LLVM vectorises). ``state`` holds per
    column the surface value under the goal and whether the goal is showing (for columns g0..g1)."""
    colour, opaque = rows[0], rows[1]
    opaque[:] = 0
    state[:] = 0
    n3 = colour.shape[0]
    for r in range(grey.shape[0]):
        for q in range(counts[r]):
            c, v = events[r, q] >> 40, events[r, q] & _VALUE_MASK
            if c < g0 or c > g1:
                pass
            elif v & _GOAL_EVENT:
                state[1, c] = v & 1
                if not v & 1:
                    v = state[0, c]  # the goal ends: the surface behind it shows again
            else:
                state[0, c] = v
                if state[1, c]:
                    v = _GOAL_EVENT | 1  # under the goal the surface only waits
            j = 3 * c
            colour[j], colour[j + 1], colour[j + 2] = _unpack(v)
            o = 255 if v else 0
            opaque[j], opaque[j + 1], opaque[j + 2] = o, o, o
        g = grey[r]
        row = flat[r * n3 : (r + 1) * n3]
        for j in range(n3):
            row[j] = colour[j] if opaque[j] else g


@kernel(fastmath=True, nrt=False)
def _unpack(v: int) -> tuple[int, int, int]:
    """RGB of a packed event value (the goal's colour for a goal-on event)."""
    if v & _GOAL_EVENT:
        return GOAL_RGB
    return v & 255, (v >> 8) & 255, (v >> 16) & 255


@kernel(fastmath=True, nrt=False, inline=True)
def _depth_at(
    r: int, y: float, n_pc: int, scratch: np.ndarray, col_w: np.ndarray, col_o: np.ndarray, segs: np.ndarray,
    circs: np.ndarray, mount_h: float,
) -> float:  # fmt: skip
    """Depth of the nearest surface at row ``r`` of a column (``y``: the row's tangent of elevation)."""
    for p in range(n_pc):
        if scratch[2, p] <= r <= scratch[3, p]:
            t = 1.0 / col_w[scratch[4, p]]
            z0, z1 = _heights(col_o[scratch[4, p]], segs, circs)
            if z0 <= mount_h + t * y <= z1:
                return t
            return ((z0 if z0 > mount_h else z1) - mount_h) / y  # on a cap
    return -mount_h / y if y < 0.0 else math.inf


@kernel(fastmath=True, nrt=False, inline=True)
def _emit_run(counts: np.ndarray, events: np.ndarray, c: int, r0: int, r1: int, last: int) -> int:
    """Goal-layer events: the goal shows in rows r0..r1 of column ``c``."""
    last = _emit(counts, events, c, r0, _GOAL_EVENT | 1, last)
    if r1 + 1 < counts.shape[0]:
        last = _emit(counts, events, c, r1 + 1, _GOAL_EVENT, last)
    return last


@kernel(fastmath=True, nrt=False, inline=True)
def _emit_goal_rows(
    c: int, r0: int, r1: int, k: float, sphere: tuple[float, float, float, float], n_pc: int, scratch: np.ndarray,
    col_w: np.ndarray, col_o: np.ndarray, segs: np.ndarray, circs: np.ndarray, optics: np.ndarray,
    yrow: np.ndarray, counts: np.ndarray, events: np.ndarray, last: int,
) -> int:  # fmt: skip
    """Goal-layer events for rows r0..r1 of column ``c``, ray tracing the sphere and depth testing each row."""
    sf, sl, sz, rad = sphere
    a0, b0 = 1.0 + k * k, sf + k * sl
    cc = sf * sf + sl * sl + sz * sz - rad * rad
    start = -1
    for r in range(r0, r1 + 1):
        y = yrow[r] * optics[2]
        a, b = a0 + y * y, b0 + y * sz
        d = b * b - a * cc
        seen = False
        if d >= 0.0:
            ts = (b - math.sqrt(d)) / a
            seen = NEAR < ts < _depth_at(r, y, n_pc, scratch, col_w, col_o, segs, circs, optics[0])
        if seen and start < 0:
            start = r
        elif not seen and start >= 0:
            last = _emit_run(counts, events, c, start, r - 1, last)
            start = -1
    if start >= 0:
        last = _emit_run(counts, events, c, start, r1, last)
    return last


@kernel(fastmath=True, nrt=False, inline=True)
def _emit_goal(
    c: int, k: float, sphere: tuple[float, float, float, float], n_pc: int, scratch: np.ndarray,
    col_w: np.ndarray, col_o: np.ndarray, w_out: np.ndarray, segs: np.ndarray, circs: np.ndarray,
    optics: np.ndarray, yrow: np.ndarray, counts: np.ndarray, events: np.ndarray,
) -> None:  # fmt: skip
    """Goal-layer events of column ``c``: the rows where the goal sphere is the nearest surface.

    The rays of the column that meet the sphere form one or two ranges of Y (the tangent of elevation) given
    by a quadratic; only rays with ray . centre > 0 meet it in front. The floor cuts them at the ray through
    the sphere's nearest floor point."""
    sf, sl, sz, rad = sphere
    mount_h, hgt = optics[0], yrow.shape[0]
    a0, b0 = 1.0 + k * k, sf + k * sl
    cc = sf * sf + sl * sl + sz * sz - rad * rad
    # A ray meets the sphere where (b0 + Y sz)^2 >= (a0 + Y^2) cc: alpha Y^2 + beta Y + gamma >= 0.
    alpha, beta, gamma = rad * rad - sf * sf - sl * sl, 2.0 * sz * b0, b0 * b0 - a0 * cc
    disc = beta * beta - 4.0 * alpha * gamma
    if abs(alpha) < 1e-12 or (alpha < 0.0 and disc < 0.0):
        if abs(alpha) < 1e-12:  # a degenerate quadratic: trace every row
            _emit_goal_rows(c, 0, hgt - 1, k, sphere, n_pc, scratch, col_w, col_o, segs, circs, optics, yrow,
                            counts, events, -1)  # fmt: skip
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
    # Depths that the sphere's part in this column spans (forward, like the hits').
    half = math.sqrt(max(rad * rad - (sf * sf + sl * sl - b0 * b0 / a0), 0.0) / a0)
    near, far = b0 / a0 - half, b0 / a0 + half
    last = -1
    if alpha < 0.0:  # one range of rays, [lo, hi]
        last = _emit_goal_span(c, k, max(lo, keep_lo), min(hi, keep_hi), near, far, exact, sphere, n_pc, scratch,
                               col_w, col_o, w_out, segs, circs, optics, yrow, counts, events, last)  # fmt: skip
    else:  # all rays, or those above hi and below lo; the upper ones first (rows grow downwards)
        up, down = (hi, lo) if disc > 0.0 else (-math.inf, math.inf)
        last = _emit_goal_span(c, k, max(up, keep_lo), keep_hi, near, far, exact, sphere, n_pc, scratch, col_w,
                               col_o, w_out, segs, circs, optics, yrow, counts, events, last)  # fmt: skip
        if disc > 0.0:
            _emit_goal_span(c, k, keep_lo, min(down, keep_hi), near, far, exact, sphere, n_pc, scratch, col_w,
                            col_o, w_out, segs, circs, optics, yrow, counts, events, last)  # fmt: skip


@kernel(fastmath=True, nrt=False, inline=True)
def _emit_goal_span(
    c: int, k: float, y_lo: float, y_hi: float, near: float, far: float, exact: bool,
    sphere: tuple[float, float, float, float], n_pc: int, scratch: np.ndarray, col_w: np.ndarray,
    col_o: np.ndarray, w_out: np.ndarray, segs: np.ndarray, circs: np.ndarray, optics: np.ndarray,
    yrow: np.ndarray, counts: np.ndarray, events: np.ndarray, last: int,
) -> int:  # fmt: skip
    """Goal-layer events for the rows whose rays, with Y in [y_lo, y_hi], meet the sphere in front. A
    surface hides them where it lies wholly in front of the sphere's depths [near, far]; rows are traced
    one by one only where a surface cuts through those depths (or ``exact`` is false)."""
    tv = optics[2]
    s0, s1 = _row_span(y_lo / tv, y_hi / tv, yrow.shape[0])
    if s0 > s1:
        return last
    if not exact:
        return _emit_goal_rows(c, s0, s1, k, sphere, n_pc, scratch, col_w, col_o, segs, circs, optics, yrow, counts,
                               events, last)  # fmt: skip
    row = s0
    for p in range(n_pc):
        p0, p1, j = scratch[2, p], scratch[3, p], scratch[4, p]
        if p1 < row or col_w[j] * far <= 1.0:
            continue  # above the rows left, or wholly behind the sphere
        if p0 > s1:
            break
        first, final = max(p0, row), min(p1, s1)
        if first > row:
            last = _emit_run(counts, events, c, row, first - 1, last)
        if near <= 0.0 or w_out[j] * near < 1.0:  # the surface cuts through the sphere (exits beyond near)
            last = _emit_goal_rows(c, first, final, k, sphere, n_pc, scratch, col_w, col_o, segs, circs, optics,
                                   yrow, counts, events, last)  # fmt: skip
        row = final + 1
    if row <= s1:
        last = _emit_run(counts, events, c, row, s1, last)
    return last
