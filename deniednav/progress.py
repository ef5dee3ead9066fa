"""Progress output of training and evaluation: a redrawing bar on a terminal, plain lines in a log.

On a terminal (``stream.isatty()``) :class:`Progress` is a tqdm bar; otherwise (output redirected to a file, a
cluster's log) it prints one plain line about every 5 % of the total, never redrawing::

    ppo lidar: 4096/20480 steps (20 %), return -3.21, success 12 %, 812 steps/s, elapsed 0:00:05, ETA 0:00:20

Its position never goes past its total. :class:`EpisodeStats` is the rolling return and success rate of the recent
training episodes that the training bars show (until an episode has ended it says so, rather than 0 %).
"""

from __future__ import annotations

import math
import sys
import time
from collections import deque
from datetime import timedelta
from typing import IO, Any

from tqdm.auto import tqdm

LINE_EVERY = 0.05
"""A non-interactive progress prints a line each time it passes another this fraction of its total."""
RECENT_EPISODES = 100
"""The rolling return and success rate are over this many recent episodes."""


class EpisodeStats:
    """The return and success of the last :data:`RECENT_EPISODES` episodes."""

    def __init__(self, size: int = RECENT_EPISODES) -> None:
        self.returns: deque[float] = deque(maxlen=size)
        self.successes: deque[bool] = deque(maxlen=size)

    def add(self, episode_return: float, success: bool) -> None:
        self.returns.append(float(episode_return))
        self.successes.append(bool(success))

    def success_rate(self) -> float | None:
        """The rolling success rate, or None before any episode ended."""
        return sum(self.successes) / len(self.successes) if self.successes else None

    def summary(self) -> str:
        """``return -3.21, success 12 %`` (rolling means), or ``no episode finished yet``."""
        if not self.returns:
            return "no episode finished yet"
        rate = self.success_rate()
        assert rate is not None
        return f"return {sum(self.returns) / len(self.returns):.2f}, success {rate:.0%}"


def _rate(per_second: float, unit: str) -> str:
    """``812 steps/s``; below one a second, the seconds each takes (``3.2 s/fig``), as tqdm shows it."""
    if 0 < per_second < 1:
        return f"{1 / per_second:.1f} s/{unit}"
    return f"{per_second:.0f} {unit}s/s"


def _clock(seconds: float) -> str:
    return str(timedelta(seconds=round(seconds)))


class Progress:
    """Progress towards ``total`` (of ``unit``), from ``initial``, on ``stream`` (default ``sys.stderr``); nothing
    at all unless ``enabled``. Use :meth:`goto` (an absolute position) or :meth:`advance`, :meth:`note` for what
    follows the counts, :meth:`write` for a message line, and :meth:`close` (or ``with``) at the end."""

    def __init__(
        self,
        total: int,
        *,
        initial: int = 0,
        desc: str = "",
        unit: str = "step",
        enabled: bool = True,
        stream: IO[str] | None = None,
    ) -> None:
        self.total, self.initial, self.desc, self.unit = max(int(total), 0), int(initial), desc, unit
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self.interactive = enabled and _isatty(self.stream)
        self.position = min(self.initial, self.total)
        self.text = ""
        self._start = time.perf_counter()
        self._next_line = self._next_mark(self.position)
        self._printed_at = -1
        self._bar: Any = None
        if self.interactive:
            self._bar = tqdm(
                total=self.total, initial=self.position, desc=desc, unit=unit, file=self.stream, dynamic_ncols=True
            )

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _next_mark(self, position: int) -> int:
        """The next position at which a non-interactive progress prints a line."""
        step = max(1, math.ceil(self.total * LINE_EVERY))
        return (position // step + 1) * step

    def goto(self, position: int) -> None:
        """Move to ``position`` (clamped to the total)."""
        position = min(int(position), self.total)
        if position <= self.position:
            return
        if self._bar is not None:
            self._bar.update(position - self.position)
        self.position = position
        if self.enabled and not self.interactive and position >= self._next_line:
            self._print_line()
            self._next_line = self._next_mark(position)

    def advance(self, n: int = 1) -> None:
        """Move on by ``n``."""
        self.goto(self.position + n)

    def note(self, text: str) -> None:
        """What follows the counts (a rolling return and success rate, for instance), shown from now on."""
        self.text = text
        if self._bar is not None:
            self._bar.set_postfix_str(text, refresh=False)

    def write(self, line: str) -> None:
        """A message on its own line (above the bar on a terminal), printed even when the progress is disabled."""
        if self._bar is not None:
            self._bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream, flush=True)

    def line(self) -> str:
        """The plain line of the current position: counts, percent, what :meth:`note` said, rate, elapsed, ETA."""
        elapsed = time.perf_counter() - self._start
        done = self.position - min(self.initial, self.total)
        rate = done / elapsed if elapsed > 0 else 0.0
        percent = self.position / self.total if self.total else 1.0
        parts = [f"{self.position}/{self.total} {self.unit}s ({percent:.0%})"]
        if self.text:
            parts.append(self.text)
        parts.append(_rate(rate, self.unit))
        eta = (self.total - self.position) / rate if rate > 0 else None
        parts.append(f"elapsed {_clock(elapsed)}" + ("" if eta is None else f", ETA {_clock(eta)}"))
        return f"{self.desc}: " * bool(self.desc) + ", ".join(parts)

    def _print_line(self) -> None:
        print(self.line(), file=self.stream, flush=True)
        self._printed_at = self.position

    def close(self) -> None:
        """End the bar; a non-interactive progress prints its last line if the last position has none yet."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif self.enabled and not self.interactive and self._printed_at != self.position:
            self._print_line()
        self._printed_at = self.position  # closed: a second close prints nothing; write() still prints


def _isatty(stream: IO[str]) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # a closed or a file-like object without isatty
        return False
