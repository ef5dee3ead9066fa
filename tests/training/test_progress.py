"""The progress output of training and evaluation: plain lines in a log, a bar on a terminal, never past the total."""

import io
import re

from deniednav.progress import EpisodeStats, Progress


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_log_gets_a_plain_line_every_five_percent_and_never_past_the_total():
    stream = io.StringIO()  # not a terminal
    with Progress(1000, desc="ppo lidar", stream=stream) as bar:
        bar.note("no episode finished yet")
        for position in range(0, 1200, 7):  # past the total: clamped
            bar.goto(position)
        bar.write("step 500: deterministic evaluation")
    text = stream.getvalue()
    assert "\r" not in text
    lines = [line for line in text.splitlines() if line.startswith("ppo lidar: ")]
    counts = [int(re.match(r"ppo lidar: (\d+)/1000 steps", line)[1]) for line in lines]  # type: ignore[index]
    assert 19 <= len(lines) <= 21 and counts == sorted(counts) and max(counts) == 1000
    bands = [count // 50 for count in counts]  # one line in each 5 % of the total
    assert bands == sorted(set(bands))
    assert lines[-1].startswith("ppo lidar: 1000/1000 steps (100%), no episode finished yet, ")
    assert all(re.search(r"\d+ steps/s, elapsed \d+:\d\d:\d\d", line) for line in lines)
    assert "ETA" in lines[0] and "step 500: deterministic evaluation" in text
    assert bar.position == 1000


def test_the_last_position_is_printed_once_and_a_resumed_bar_counts_from_its_start():
    stream = io.StringIO()
    bar = Progress(100, initial=40, unit="episode", stream=stream)
    bar.goto(42)
    bar.close()
    bar.close()
    assert stream.getvalue().splitlines() == [stream.getvalue().splitlines()[0]]
    assert stream.getvalue().startswith("42/100 episodes (42%), ")


def test_a_terminal_gets_a_redrawn_bar_and_disabled_progress_prints_nothing():
    terminal = Terminal()
    with Progress(100, desc="evaluate", unit="episode", stream=terminal) as bar:
        bar.advance(150)
        bar.note("return -1.00, success 0%")
    assert bar.position == 100 and "\r" in terminal.getvalue() and "100/100" in terminal.getvalue()
    quiet = io.StringIO()
    with Progress(100, enabled=False, stream=quiet) as bar:
        bar.goto(100)
    assert quiet.getvalue() == ""


def test_episode_stats_say_so_until_an_episode_ends():
    stats = EpisodeStats(size=2)
    assert stats.summary() == "no episode finished yet" and stats.success_rate() is None
    stats.add(-1.0, False)
    stats.add(3.0, True)
    stats.add(5.0, True)  # the oldest drops out
    assert stats.summary() == "return 4.00, success 100%" and stats.success_rate() == 1.0


def test_a_slow_rate_is_given_as_seconds_per_unit(monkeypatch):
    monkeypatch.setattr("deniednav.progress.time.perf_counter", lambda: 100.0)
    bar = Progress(8, unit="fig", stream=io.StringIO())  # started at 100 s
    monkeypatch.setattr("deniednav.progress.time.perf_counter", lambda: 112.0)
    bar.position = 4  # 4 figures in 12 s
    assert "3.0 s/fig" in bar.line() and "figs/s" not in bar.line()
