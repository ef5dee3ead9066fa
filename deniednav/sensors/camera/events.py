"""Row events: "from row r on, column c shows value v", the currency between the shade and sweep phases.

An event packs ``column << 40 | value``; a value is 0xFFBBGGRR for a surface, 0 for floor / background, or has
:data:`GOAL_EVENT` set for the goal layer (bit 0: on or off).
"""

from __future__ import annotations

from deniednav.jit import kernel
from deniednav.sensors.camera.bundles import Events

GOAL_EVENT = 1 << 32
VALUE_MASK = (1 << 40) - 1


@kernel(fastmath=True, nrt=False, inline=True)
def emit(events: Events, c: int, r: int, value: int, last: int) -> int:
    """From row ``r`` on, column ``c`` shows ``value`` (0xFFBBGGRR, 0 for floor / background, or a goal-layer
    event). Rows must not decrease within a column and layer; a second event at the same row replaces the
    first. Returns r (the ``last`` of the next call)."""
    counts, packed = events.counts, events.packed
    if r == last:
        packed[r, counts[r] - 1] = c << 40 | value
    else:
        packed[r, counts[r]] = c << 40 | value
        counts[r] += 1
    return r
