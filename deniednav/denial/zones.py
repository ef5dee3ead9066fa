"""Denial zones as data: axis-aligned squares per sensor, placed at random every episode or fixed (SPEC 4.3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deniednav.jit import kernel
from deniednav.sim.rng import uniform


@dataclass(frozen=True)
class ZoneSpec:
    """How one sensor's zone is sized and placed."""

    side: float
    """Side of the square [m]; 0 means no zone."""
    placement: str = "random"
    """``random``: centre uniform in the bounds shrunk by side / 2, every episode; ``static``: at ``center``."""
    center: tuple[float, float] = (0.0, 0.0)
    """Centre of a static zone [m]."""

    @property
    def active(self) -> bool:
        return self.side > 0

    def validate(self, bounds: np.ndarray, sensor: str) -> None:
        """Raise a ``ValueError`` naming the argument if the zone does not fit the map's bounds."""
        size = min(bounds[1] - bounds[0], bounds[3] - bounds[2])
        if self.side < 0 or self.side > size:
            raise ValueError(
                f"{sensor}_zone={self.side} m is not allowed: the side must be in [0, {size:g}] m (the map's size)"
            )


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


@kernel()
def sample_centers(mask: np.ndarray, stream: np.ndarray, side: float, bounds: np.ndarray, out: np.ndarray) -> None:
    """Draw a random centre in ``bounds`` shrunk by ``side / 2`` for every masked environment, in place."""
    half = 0.5 * side
    for i in range(mask.shape[0]):
        if mask[i]:
            out[i, 0] = uniform(stream, i, bounds[0] + half, bounds[1] - half)
            out[i, 1] = uniform(stream, i, bounds[2] + half, bounds[3] - half)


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
