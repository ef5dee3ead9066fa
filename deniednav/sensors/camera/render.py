"""render_camera: the batch entry point, one kernel call for the whole batch (single-threaded)."""

from __future__ import annotations

import math

import numpy as np

from deniednav.jit import kernel
from deniednav.sensors.camera.bundles import Scene, Storage, View, carve, storage
from deniednav.sensors.camera.collect import collect_circles, collect_segments
from deniednav.sensors.camera.config import CameraConfig, Optics, optics_of, palette_of
from deniednav.sensors.camera.shade import shade_columns
from deniednav.sensors.camera.sweep import draw_lines, sweep
from deniednav.sim.geometry import Geometry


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
    scene = (geometry.segments, geometry.segment_material, geometry.circles, geometry.circle_material)
    store = storage(len(geometry.segments), len(geometry.circles), config.height, config.width)
    # Plain tuples cross into the kernel, which names them: numba dispatches a NamedTuple argument about 1 us
    # slower than a tuple of the same fields.
    _render(scene, poses, goals, tuple(optics_of(config)), tuple(store), out)
    return out


@kernel(fastmath=True, nrt=False)
def _render(
    scene_fields: tuple,
    poses: np.ndarray,
    goals: np.ndarray,
    optics_fields: tuple,
    store_fields: tuple,
    out: np.ndarray,
) -> None:
    """Render ``out[i]`` for each pose: collect hits, turn columns into row events, sweep the rows.

    ``scene_fields``, ``optics_fields`` and ``store_fields`` are the fields of a :class:`Scene`, an
    :class:`Optics` and a :class:`Storage`."""
    scene, optics = Scene(*scene_fields), Optics(*optics_fields)
    work, palette = carve(Storage(*store_fields)), palette_of(optics.colours, optics.patterns)
    for i in range(out.shape[0]):
        fx, fy = math.cos(poses[i, 2]), math.sin(poses[i, 2])
        view = View(poses[i, 0] + optics.mount_offset * fx, poses[i, 1] + optics.mount_offset * fy, fx, fy)
        work.hits.n[:] = 0
        collect_segments(scene, view, optics, work.hits, work.frames)
        collect_circles(scene, view, optics, work.hits, work.frames)
        work.events.counts[:] = 0
        work.events.line_count[0] = 0
        g0, g1 = shade_columns(scene, view, goals[i, 0], goals[i, 1], optics, palette, work)
        flat = out[i].reshape(-1)
        sweep(flat, work.events, optics.grey, work.rows, g0, g1)
        draw_lines(flat, work.events)
