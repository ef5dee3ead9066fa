"""Phase 3, sweep: the row events become the image, rows top to bottom.

Each row applies its events to the current row, then one vectorised select writes it, taking the floor /
background grey of that row where no surface is open. Cost grows with what is in view (columns x visible
runs), not with pixels x obstacles.
"""

from __future__ import annotations

import numpy as np

from deniednav.jit import kernel
from deniednav.sensors.camera.bundles import Events, Rows
from deniednav.sensors.camera.config import GOAL_RGB
from deniednav.sensors.camera.events import GOAL_EVENT, VALUE_MASK


@kernel(fastmath=True, nrt=False)
def sweep(flat: np.ndarray, events: Events, grey: np.ndarray, rows: Rows, g0: int, g1: int) -> None:
    """Write the image row by row: apply the row's events to the current row, then pick per byte the open
    surface or the floor / background grey (a branch-free select that LLVM vectorises). ``rows`` holds per
    column the surface value under the goal and whether the goal is showing (for columns g0..g1)."""
    colour, opaque, under, showing = rows.colour, rows.opaque, rows.under, rows.showing
    counts, packed = events.counts, events.packed
    opaque[:] = 0
    under[:] = 0
    showing[:] = 0
    n3 = colour.shape[0]
    for r in range(grey.shape[0]):
        for q in range(counts[r]):
            c, v = packed[r, q] >> 40, packed[r, q] & VALUE_MASK
            if c < g0 or c > g1:
                pass
            elif v & GOAL_EVENT:
                showing[c] = v & 1
                if not v & 1:
                    v = under[c]  # the goal ends: the surface behind it shows again
            else:
                under[c] = v
                if showing[c]:
                    v = GOAL_EVENT | 1  # under the goal the surface only waits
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
    if v & GOAL_EVENT:
        return GOAL_RGB
    return v & 255, (v >> 8) & 255, (v >> 16) & 255


@kernel(fastmath=True, nrt=False)
def draw_lines(flat: np.ndarray, events: Events) -> None:
    """Write the mortar line pixels over the swept image, unless the goal is in front of them."""
    for j in range(events.line_count[0]):
        p, v = events.lines[j] >> 32, events.lines[j]
        if not (flat[p] == 255 and flat[p + 1] == 0 and flat[p + 2] == 255):  # unless the goal is in front
            flat[p], flat[p + 1], flat[p + 2] = v & 255, (v >> 8) & 255, (v >> 16) & 255
