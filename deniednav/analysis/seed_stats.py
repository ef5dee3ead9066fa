"""The report's "Results across seeds" section: per study group, each seed group's mean and IQM across its seeds
with stratified-bootstrap 95 % confidence intervals (a table and an interval figure), the probability that
zone-trained seeds beat clean-trained ones at each evaluation zone size, and a performance profile.

The numbers come from :mod:`deniednav.analysis.aggregate` (rliable's estimators); a policy with one seed is shown
with its point value as "1 seed", never with an interval.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import PercentFormatter

from deniednav.analysis.aggregate import (
    CONFIDENCE,
    IntervalEstimates,
    group_scores,
    interval_estimates,
    performance_profile,
    probability_of_improvement,
)
from deniednav.analysis.page import Page, Table
from deniednav.analysis.results import Results
from deniednav.analysis.seeds import MEAN_SUFFIX, seed_groups
from deniednav.analysis.studies import UserStudy, regime, regime_title, study_groups
from deniednav.analysis.style import new_figure, series_style, side_label, styled

REPORT_REPS = 10_000
"""Bootstrap resamples behind every interval of the section."""
TAUS = np.linspace(0.0, 1.0, 101)
"""Success-rate thresholds of the performance profile."""
ALL_ZONES = "all zones"


@dataclass(frozen=True)
class SeedEntry:
    """One row set of the section: a seed group (two or more seeds) or a policy trained on one seed."""

    name: str
    """The seed group's name, or the policy id."""
    label: str
    """How tables and figures name it: ``ppo, trained clean`` unless that is ambiguous in the study group."""
    members: tuple[str, ...]
    """Its policy ids, by seed."""
    algo: str
    regime: tuple[float, ...]
    """Training zone side(s) of the denied sensor(s) (:func:`~deniednav.analysis.studies.regime`)."""
    scores: np.ndarray
    """``(seeds, zones)`` success rates."""
    zones: tuple[float, ...]

    @property
    def seeds(self) -> int:
        return len(self.members)

    @property
    def seeds_text(self) -> str:
        return "1 seed" if self.seeds == 1 else f"{self.seeds} seeds"


def add_seed_statistics(
    page: Page,
    results: Results,
    colors: Mapping[str, str] | None = None,
    reps: int = REPORT_REPS,
    studies: Sequence[UserStudy] = (),
) -> None:
    """Add the section when the results hold a seed group: per study group that has one, the table and figure of
    mean and IQM with 95 % intervals, the probability of improvement of zone-trained over clean-trained seed groups
    of the same algorithm, and a performance profile when a seed group was evaluated at two or more zones.
    ``colors`` (policy id or seed-group name -> colour) keeps each policy's colour of the rest of the page;
    ``studies`` (a suite's) group and title the evaluations as the rest of the page does."""
    groups = seed_groups(results.policies)
    if not groups:
        return
    found = [(s, seed_entries(s.summary, groups)) for s in study_groups(results.summary, studies)]
    found = [(s, e) for s, e in found if any(x.seeds >= 2 for x in e)]
    if not found:
        return
    page.heading(2, "Results across seeds")
    page.text(
        "Policies that differ only in their training seed form a seed group; each seed is one run. Per group and "
        "evaluation zone: the mean and the interquartile mean (IQM: the mean of the middle 50 % of runs, rliable's "
        "aggregate_iqm) of the success rate across seeds, and over all zones together (runs x zones). Intervals are "
        f"{_percent(CONFIDENCE)} stratified-bootstrap confidence intervals across the training seeds, {reps} "
        "resamples: the seeds are resampled with replacement within each zone, independently of the other zones, and "
        "the interval is the 2.5th to 97.5th percentile of the resampled statistic (rliable's method). They say "
        "how much the result could move with other seeds, not how noisy one policy's evaluation is."
    )
    page.text(
        "With 2 or 3 seeds these intervals are wide and coarse: the bootstrap can only recombine the seeds there "
        "are, so with 2 seeds the interval at one zone is exactly the range from the lower to the higher seed. "
        "With fewer than 4 runs a 25 % trim removes nothing, so at one zone the IQM equals the mean. A policy "
        "trained on one seed is listed with its value as '1 seed' and never gets an interval."
    )
    for study, entries in found:
        _study_section(page, study.title, entries, colors or {}, reps)


def seed_entries(summary: pd.DataFrame, groups: Mapping[str, Sequence[str]]) -> list[SeedEntry]:
    """The seed groups (their members present in one study group's ``summary``) and the other policies of it, as
    one-seed entries; sorted by training regime, then label."""
    present = list(dict.fromkeys(summary["policy_id"].astype(str)))
    grouped: dict[str, list[str]] = {}
    for name, members in groups.items():
        own = [m for m in members if m in present]
        if own:
            grouped[name] = own
    taken = {m for members in grouped.values() for m in members}
    sets = [(name, members) for name, members in grouped.items()]
    sets += [(p, [p]) for p in present if p not in taken]
    first = summary.drop_duplicates("policy_id").set_index("policy_id")
    raw = []
    for name, members in sets:
        row = first.loc[members[0]]
        scores, zones = group_scores(summary, members)
        raw.append((name, members, str(row["algo"]), regime(row), scores, zones))
    plain = [f"{algo}, {regime_title(sides)}" for _, _, algo, sides, _, _ in raw]
    entries = [
        SeedEntry(name, label if plain.count(label) == 1 else name, tuple(members), algo, sides, scores, zones)
        for (name, members, algo, sides, scores, zones), label in zip(raw, plain, strict=True)
    ]
    return sorted(entries, key=lambda e: (e.regime, e.label))


def _study_section(page: Page, title: str, entries: list[SeedEntry], colors: Mapping[str, str], reps: int) -> None:
    page.heading(3, f"Across seeds: {title}")
    estimates = {e.name: _estimates(e, reps) for e in entries}
    page.table(interval_table(entries, estimates))
    span = _span_words(entries, reps)
    colours = entry_colours(entries, colors)
    fig = interval_figure(entries, estimates, colours, title)
    page.figure(
        f"seeds_intervals_{title}",
        fig,
        f"Mean and IQM of the success rate across seeds: {title}. Bars: {span}; the vertical line is the point "
        "value. A diamond without a bar is a policy with one seed (no interval).",
    )
    _improvement_part(page, entries, reps)
    profiled = [e for e in entries if len(e.zones) >= 2]
    if any(e.seeds >= 2 for e in profiled):
        fig = profile_figure(profiled, colours, title, reps)
        page.figure(
            f"seeds_profile_{title}",
            fig,
            f"Performance profile: {title}. The fraction of runs (seeds x evaluation zones) whose success rate is "
            f"above each threshold; bands: {span}. A dashed line without a band is a policy with one seed.",
        )


def _estimates(entry: SeedEntry, reps: int) -> dict[str, IntervalEstimates]:
    """Per zone (its label) and, with two or more zones, over all zones: the entry's interval estimates."""
    out = {side_label(z): interval_estimates(entry.scores[:, [j]], reps=reps) for j, z in enumerate(entry.zones)}
    if len(entry.zones) >= 2:
        out[ALL_ZONES] = interval_estimates(entry.scores, reps=reps)
    return out


def interval_table(entries: Sequence[SeedEntry], estimates: Mapping[str, Mapping[str, IntervalEstimates]]) -> Table:
    """One row per entry and condition: seeds, mean [CI] and IQM [CI] in % ("1 seed" in place of an interval)."""
    ci = _percent(CONFIDENCE)
    header = ("policies", "seeds", "eval zone [m]", f"mean [{ci} CI] [%]", f"IQM [{ci} CI] [%]")
    rows = []
    for e in entries:
        for condition, est in estimates[e.name].items():
            mean, iqm = _value(est.mean, est.mean_ci), _value(est.iqm, est.iqm_ci)
            rows.append((e.label, str(e.seeds), _condition(condition, e.zones), mean, iqm))
    return Table(header, tuple(rows))


def _value(point: float, ci: tuple[float, float] | None) -> str:
    if ci is None:
        return f"{100 * point:.1f} (1 seed)"
    return f"{100 * point:.1f} [{100 * ci[0]:.1f}, {100 * ci[1]:.1f}]"


def _condition(condition: str, zones: tuple[float, ...]) -> str:
    if condition != ALL_ZONES:
        return condition
    return f"{ALL_ZONES} ({', '.join(side_label(z) for z in zones)})"


def _improvement_part(page: Page, entries: list[SeedEntry], reps: int) -> None:
    """P(zone-trained > clean-trained) for every pair of seed groups of one algorithm, when both regimes have one."""
    seeded = [e for e in entries if e.seeds >= 2]
    clean = [e for e in seeded if not any(e.regime)]
    zoned = [e for e in seeded if any(e.regime)]
    if not clean or not zoned:
        if any(not any(e.regime) for e in entries) and any(any(e.regime) for e in entries):
            page.text(
                "Probability of improvement (zone-trained vs clean-trained) needs a seed group in both regimes; "
                "here only " + ("the zone-trained" if zoned else "the clean-trained") + " policies have one."
            )
        return
    pairs = [(z, c) for z in zoned for c in clean if z.algo == c.algo]
    if not pairs:
        page.text("No zone-trained and clean-trained seed groups share an algorithm: no probability of improvement.")
        return
    ci = _percent(CONFIDENCE)
    names = "; ".join(f"{z.label} ({z.seeds_text}) vs {c.label} ({c.seeds_text})" for z, c in pairs)
    page.text(
        "Probability of improvement: the probability that a seed of the zone-trained group reaches a higher "
        "success rate than a seed of the clean-trained group at the same evaluation zone (ties count one half; "
        "rliable's probability_of_improvement); 0.5 is no difference. Over all zones it is the average over "
        f"zones. Pairs (same algorithm): {names}. Intervals: {ci} stratified-bootstrap CI, the seeds of both "
        f"groups resampled independently within each zone, {reps} resamples."
    )
    header = ("zone-trained", "clean-trained", "eval zone [m]", f"P(zone-trained > clean-trained) [{ci} CI]")
    rows = []
    for z, c in pairs:
        common = [zone for zone in z.zones if zone in c.zones]
        for zone in common:
            x, y = z.scores[:, [z.zones.index(zone)]], c.scores[:, [c.zones.index(zone)]]
            rows.append((z.label, c.label, side_label(zone), _probability(x, y, reps)))
        if len(common) >= 2:
            x = z.scores[:, [z.zones.index(zone) for zone in common]]
            y = c.scores[:, [c.zones.index(zone) for zone in common]]
            rows.append((z.label, c.label, _condition(ALL_ZONES, tuple(common)), _probability(x, y, reps)))
    page.table(Table(header, tuple(rows)))


def _probability(x: np.ndarray, y: np.ndarray, reps: int) -> str:
    result = probability_of_improvement(x, y, reps=reps)
    assert result.ci is not None  # both sides are seed groups
    return f"{result.probability:.2f} [{result.ci[0]:.2f}, {result.ci[1]:.2f}]"


def _span_words(entries: Sequence[SeedEntry], reps: int) -> str:
    counts = sorted({e.seeds for e in entries if e.seeds >= 2})
    seeds = " or ".join(str(n) for n in counts)
    return f"{_percent(CONFIDENCE)} stratified-bootstrap CI across {seeds} training seeds, {reps} resamples"


def _percent(fraction: float) -> str:
    return f"{100 * fraction:g} %"


def entry_colours(entries: Sequence[SeedEntry], colors: Mapping[str, str]) -> dict[str, str]:
    """Entry name -> colour: the page's colour of the group's mean bars (a group's name is also its lowest seed's
    policy id, whose own bars have another colour), else of the entry, else of its first seed; else the palette in
    order."""
    out: dict[str, str] = {}
    for i, e in enumerate(entries):
        keys = (e.name + MEAN_SUFFIX.format(n=e.seeds), e.name, *e.members)
        out[e.name] = next((colors[k] for k in keys if k in colors), series_style(i)["color"])
    return out


@styled
def interval_figure(
    entries: Sequence[SeedEntry],
    estimates: Mapping[str, Mapping[str, IntervalEstimates]],
    colours: Mapping[str, str],
    title: str | None = None,
) -> Figure:
    """rliable's interval-estimate plot: one panel per statistic (mean, IQM), one block of rows per condition (each
    zone, then all zones), one row per entry; a bar over its interval with a line at the point value, or for one
    seed a diamond alone."""
    zones = sorted({z for e in entries for z in e.zones})
    conditions = [side_label(z) for z in zones]
    conditions += [ALL_ZONES] if any(ALL_ZONES in estimates[e.name] for e in entries) else []
    rows = len(conditions) * len(entries) + len(conditions) - 1
    fig = new_figure(8.0, 1.4 + 0.22 * rows + 0.22 * len(entries))
    axes = fig.subplots(1, 2, sharey=True)
    for ax, stat in zip(axes, ("mean", "iqm"), strict=True):
        _interval_panel(ax, entries, estimates, colours, conditions, stat)
        ax.set_title("Mean" if stat == "mean" else "IQM (interquartile mean)")
        ax.set_xlim(-0.02, 1.02)
        ax.xaxis.set_major_formatter(PercentFormatter(1.0))
        ax.set_xlabel("success rate")
        ax.grid(False, axis="y")
    ticks = [(len(conditions) - 1 - i) * (len(entries) + 1) + (len(entries) - 1) / 2 for i in range(len(conditions))]
    axes[0].set_yticks(ticks, [c if c == ALL_ZONES else f"zone {c}" for c in conditions])
    handles = [
        Line2D([], [], color=colours[e.name], lw=6, alpha=0.75)
        if e.seeds >= 2
        else Line2D([], [], color=colours[e.name], marker="D", lw=0, markerfacecolor="white")
        for e in entries
    ]
    fig.legend(handles, [f"{e.label} ({e.seeds_text})" for e in entries], loc="outside lower center", ncols=2)
    if title:
        fig.suptitle(f"Across seeds: {title}")
    return fig


def _interval_panel(
    ax: Axes,
    entries: Sequence[SeedEntry],
    estimates: Mapping[str, Mapping[str, IntervalEstimates]],
    colours: Mapping[str, str],
    conditions: Sequence[str],
    stat: str,
) -> None:
    for ci_index, condition in enumerate(conditions):
        base = (len(conditions) - 1 - ci_index) * (len(entries) + 1)
        for k, e in enumerate(entries):
            est = estimates[e.name].get(condition)
            if est is None:
                continue
            y = base + len(entries) - 1 - k
            point = est.mean if stat == "mean" else est.iqm
            interval = est.mean_ci if stat == "mean" else est.iqm_ci
            if interval is None:
                ax.plot([point], [y], marker="D", color=colours[e.name], markerfacecolor="white", lw=0)
                continue
            ax.barh(
                y,
                max(interval[1] - interval[0], 0.004),
                left=interval[0],
                height=0.7,
                color=colours[e.name],
                alpha=0.75,
            )
            ax.vlines(point, y - 0.4, y + 0.4, color="white", lw=3.5)  # the point shows on a dark bar too
            ax.vlines(point, y - 0.4, y + 0.4, color="black", lw=1.5)


@styled
def profile_figure(
    entries: Sequence[SeedEntry], colours: Mapping[str, str], title: str | None = None, reps: int = REPORT_REPS
) -> Figure:
    """rliable's performance profile (score distribution) of each entry over its seeds x zones, with a band over
    the interval for seed groups; a dashed line without band for one seed."""
    fig = new_figure(6.0, 4.0)
    ax = fig.subplots()
    for e in entries:
        profile = performance_profile(e.scores, TAUS, reps=reps)
        colour = colours[e.name]
        label = f"{e.label} ({e.seeds_text})"
        style = "-" if profile.low is not None else "--"
        ax.plot(profile.taus, profile.fraction, color=colour, label=label, ls=style, drawstyle="steps-post")
        if profile.low is not None and profile.high is not None:
            ax.fill_between(profile.taus, profile.low, profile.high, color=colour, alpha=0.2, lw=0, step="post")
    ax.set_xlim(0.0, 1.0)
    ax.set_ylim(0.0, 1.02)
    ax.xaxis.set_major_formatter(PercentFormatter(1.0))
    ax.yaxis.set_major_formatter(PercentFormatter(1.0))
    ax.set_xlabel("success rate threshold")
    ax.set_ylabel("fraction of runs above it")
    fig.legend(loc="outside lower center", ncols=2)
    if title:
        fig.suptitle(f"Performance profile: {title}")
    return fig
