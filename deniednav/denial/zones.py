"""The paper's square denial zones (SPEC 4.3): the kernels that place them and say who is inside.

A square zone is a :class:`deniednav.denial.shapes.Zone` (an always-on square); these kernels keep its edge test
(``|d| <= side / 2``, a point on the edge is inside) and its falloff exactly as the reference computes them."""

from __future__ import annotations

import numpy as np

from deniednav.jit import kernel
from deniednav.sim.rng import uniform


def check_side(sensor: str, side: float, bounds: np.ndarray) -> None:
    """A ``ValueError`` naming the argument (``lidar_zone`` ...) unless a square of ``side`` fits the map's bounds."""
    size = min(bounds[1] - bounds[0], bounds[3] - bounds[2])
    if side < 0 or side > size:
        raise ValueError(f"{sensor}_zone={side} m is not allowed: the side must be in [0, {size:g}] m (the map's size)")


def inside(positions: np.ndarray, centers: np.ndarray, side: float) -> np.ndarray:
    """Which positions (N, 2) lie in their zone (centres (N, 2)); a point on the edge is inside."""
    out = np.zeros(len(positions), dtype=np.bool_)
    if side > 0:
        _inside(positions, centers, 0.5 * side, out)
    return out


@kernel()
def _inside(positions: np.ndarray, centers: np.ndarray, half: float, out: np.ndarray) -> None:
    for i in range(positions.shape[0]):
        out[i] = abs(positions[i, 0] - centers[i, 0]) <= half and abs(positions[i, 1] - centers[i, 1]) <= half


def sample_centers(mask: np.ndarray, stream: np.ndarray, side: float, bounds: np.ndarray, out: np.ndarray) -> None:
    """Draw a random centre in ``bounds`` shrunk by ``side / 2`` for every masked environment, in place."""
    sample_rectangle_centers(mask, stream, 0.5 * side, 0.5 * side, bounds, out)


@kernel()
def sample_rectangle_centers(
    mask: np.ndarray, stream: np.ndarray, hx: float, hy: float, bounds: np.ndarray, out: np.ndarray
) -> None:
    """Draw the centre of a rectangle of half extents ``hx``, ``hy`` uniform in ``bounds`` (the rectangle inside
    them) for every masked environment, in place: x then y from each environment's stream."""
    for i in range(mask.shape[0]):
        if mask[i]:
            out[i, 0] = uniform(stream, i, bounds[0] + hx, bounds[1] - hx)
            out[i, 1] = uniform(stream, i, bounds[2] + hy, bounds[3] - hy)


def full_severity(severity: np.ndarray | None, n: int) -> np.ndarray:
    """The per-row severity a graded effect was given as float64, or 1 for every one of ``n`` rows (None)."""
    return np.ones(n) if severity is None else np.asarray(severity, dtype=np.float64)


def severity(positions: np.ndarray, centers: np.ndarray, side: float) -> np.ndarray:
    """How deep each position (N, 2) is in its square zone (centres (N, 2)): 1 at the centre, falling linearly to 0
    at the edge (and 0 outside), by the larger of the two axis distances."""
    out = np.zeros(len(positions))
    if side > 0:
        _severity(positions, centers, 0.5 * side, out)
    return out


@kernel()
def _severity(positions: np.ndarray, centers: np.ndarray, half: float, out: np.ndarray) -> None:
    for i in range(positions.shape[0]):
        depth = max(abs(positions[i, 0] - centers[i, 0]), abs(positions[i, 1] - centers[i, 1])) / half
        out[i] = min(max(1.0 - depth, 0.0), 1.0)
