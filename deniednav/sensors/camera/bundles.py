"""The named bundles the camera's kernels pass around, and the workspace they fill.

Each is a NamedTuple, which numba compiles to a struct: a kernel reads ``hits.inv_depth[c, j]`` or
``view.fx`` instead of the k-th entry of a positional array.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from deniednav.jit import kernel
from deniednav.sensors.camera.config import MAX_HITS


class Scene(NamedTuple):
    """The map's obstacles, as :class:`deniednav.sim.geometry.Geometry` lays them out."""

    segments: np.ndarray
    """Box edges (S, 8): ``ax, ay, bx, by, nx, ny, z0, z1``; four per box, in box order."""
    segment_material: np.ndarray
    """Material code per edge (S,)."""
    circles: np.ndarray
    """Cylinders (C, 5): ``cx, cy, r, z0, z1``."""
    circle_material: np.ndarray
    """Material code per cylinder (C,)."""


class View(NamedTuple):
    """Where one image is taken from: the optical centre and the unit forward direction (world frame)."""

    x: float
    y: float
    fx: float
    fy: float


class Sphere(NamedTuple):
    """The goal sphere in the camera frame [m]."""

    forward: float
    left: float
    up: float
    radius: float


class Look(NamedTuple):
    """What one hit looks like: where on its surface it lies, and how it is lit."""

    u: float
    """Surface coordinate along the footprint's outline [m]."""
    du: float
    """Footprint of one column along u [m]."""
    light: float
    """Lambert lighting (ambient + diffuse)."""
    z0: float
    """Bottom of the obstacle [m]."""
    z1: float
    """Top of the obstacle [m]."""
    material: int


class Face(NamedTuple):
    """How a side face at one depth maps heights to rows."""

    rows_per_metre: float
    courses_per_row: float
    """1 / (rows per course of the material's pattern)."""
    row_of_floor: float
    """(Fractional) row of height 0; height z lies at ``row_of_floor - z * rows_per_metre``."""


class Hits(NamedTuple):
    """Per column, the hits a ray meets, nearest first."""

    n: np.ndarray
    """Hits per column (W,)."""
    inv_depth: np.ndarray
    """1 / depth of each hit (W, MAX_HITS)."""
    obj: np.ndarray
    """Object of each hit (W, MAX_HITS): a box edge, or a cylinder numbered after the edges."""


class Frames(NamedTuple):
    """Per object, its camera-frame data (written by the collect phase, for the objects it sees)."""

    dist: np.ndarray
    """Per edge (S,): signed distance of the camera from the edge's line (< 0 in front)."""
    normal_f: np.ndarray
    """Per edge: the outward normal's forward component."""
    normal_l: np.ndarray
    """Per edge: the outward normal's left component."""
    u_origin: np.ndarray
    """Per edge: the surface coordinate of the camera's foot on the edge's line [m]."""
    tangent_f: np.ndarray
    """Per edge: the unit tangent's forward component."""
    tangent_l: np.ndarray
    """Per edge: the unit tangent's left component."""
    length: np.ndarray
    """Per edge: its length [m]."""
    forward: np.ndarray
    """Per cylinder (C,): the centre's forward coordinate [m]."""
    left: np.ndarray
    """Per cylinder: the centre's left coordinate [m]."""


class Pieces(NamedTuple):
    """One column's visible row runs and the interval lists that build them."""

    first: np.ndarray
    """First row of each run (H + 1,)."""
    last: np.ndarray
    """Last row of each run."""
    hit: np.ndarray
    """Index of the run's hit in the column's list."""
    cover_lo: np.ndarray
    """Sorted disjoint covered intervals, first rows (H + 1,)."""
    cover_hi: np.ndarray
    """... and last rows."""
    exit_w: np.ndarray
    """1 / exit depth of each hit of the column (MAX_HITS,)."""


class Events(NamedTuple):
    """The row events of one image and the mortar line pixels written after the sweep."""

    counts: np.ndarray
    """Events per row (H,)."""
    packed: np.ndarray
    """Row events (H, 2 W): column << 40 | value."""
    line_count: np.ndarray
    """Number of line pixels (1,)."""
    lines: np.ndarray
    """Line pixels (W H,): pixel byte offset << 32 | colour."""


class Rows(NamedTuple):
    """The sweep's current row and the goal state per column."""

    colour: np.ndarray
    """Current row's bytes (3 W,), uint8."""
    opaque: np.ndarray
    """255 where a surface is open, 0 for floor / background (3 W,), uint8."""
    under: np.ndarray
    """Per column, the surface value under the goal (W,)."""
    showing: np.ndarray
    """Per column, whether the goal is showing (W,)."""


class Workspace(NamedTuple):
    """Scratch arrays of the kernel, reused between calls (the kernel holds the GIL: no two calls overlap)."""

    hits: Hits
    frames: Frames
    pieces: Pieces
    events: Events
    rows: Rows


class Storage(NamedTuple):
    """Where the workspace lives: three flat buffers and the sizes that carve them.

    Only these cross from Python into the kernel (numba unboxes every array argument on every call, so a
    workspace of 25 arrays would cost more than the rendering of a small image); :func:`carve` cuts them into
    the :class:`Workspace` views inside the kernel."""

    ints: np.ndarray
    floats: np.ndarray
    octets: np.ndarray
    n_segments: int
    n_circles: int
    height: int
    width: int


@lru_cache(maxsize=8)
def storage(n_segments: int, n_circles: int, hgt: int, wid: int) -> Storage:
    """The workspace's storage for a map of that many edges and cylinders and an image of ``hgt`` x ``wid``;
    reused between calls (the kernel holds the GIL: no two calls overlap)."""
    n_ints = wid * (1 + MAX_HITS) + 5 * (hgt + 1) + hgt + 2 * wid * hgt + 1 + wid * hgt + 2 * wid
    n_floats = wid * MAX_HITS + 7 * n_segments + 2 * n_circles + MAX_HITS
    return Storage(
        np.zeros(n_ints, np.int64),
        np.zeros(n_floats),
        np.zeros(6 * wid, np.uint8),
        n_segments,
        n_circles,
        hgt,
        wid,
    )


@kernel(fastmath=True, nrt=False, inline=True)
def _nth(buffer: np.ndarray, start: int, n: int, k: int) -> np.ndarray:
    """The k-th block of ``n`` entries of ``buffer`` from ``start`` on."""
    return buffer[start + k * n : start + (k + 1) * n]


@kernel(fastmath=True, nrt=False, inline=True)
def carve(store: Storage) -> Workspace:
    """The :class:`Workspace` as views of ``store``'s buffers."""
    wid, hgt, n_seg, n_circ = store.width, store.height, store.n_segments, store.n_circles
    ints, floats = store.ints, store.floats
    n_hits = wid * MAX_HITS
    inv_depth = floats[:n_hits].reshape((wid, MAX_HITS))
    at = n_hits
    hits = Hits(ints[:wid], inv_depth, ints[wid : wid + n_hits].reshape((wid, MAX_HITS)))
    frames = Frames(
        _nth(floats, at, n_seg, 0),
        _nth(floats, at, n_seg, 1),
        _nth(floats, at, n_seg, 2),
        _nth(floats, at, n_seg, 3),
        _nth(floats, at, n_seg, 4),
        _nth(floats, at, n_seg, 5),
        _nth(floats, at, n_seg, 6),
        _nth(floats, at + 7 * n_seg, n_circ, 0),
        _nth(floats, at + 7 * n_seg, n_circ, 1),
    )
    at += 7 * n_seg + 2 * n_circ
    exit_w = floats[at : at + MAX_HITS]
    i, run = wid + n_hits, hgt + 1
    pieces = Pieces(
        _nth(ints, i, run, 0),
        _nth(ints, i, run, 1),
        _nth(ints, i, run, 2),
        _nth(ints, i, run, 3),
        _nth(ints, i, run, 4),
        exit_w,
    )
    i += 5 * run
    counts = ints[i : i + hgt]
    i += hgt
    packed = ints[i : i + 2 * wid * hgt].reshape((hgt, 2 * wid))
    i += 2 * wid * hgt
    events = Events(counts, packed, ints[i : i + 1], ints[i + 1 : i + 1 + wid * hgt])
    i += 1 + wid * hgt
    rows = Rows(store.octets[: 3 * wid], store.octets[3 * wid :], ints[i : i + wid], ints[i + wid : i + 2 * wid])
    return Workspace(hits, frames, pieces, events, rows)
