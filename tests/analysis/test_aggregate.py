"""Results across seeds: rliable's estimators on a fixed small table, checked against rliable.metrics and a port of
rliable.library's stratified bootstrap; seed grouping; the report's section."""

import json

import numpy as np
import pandas as pd
import pytest
import scipy.stats
from rliable import metrics

from deniednav.analysis.aggregate import (
    group_scores,
    improvement,
    interval_estimates,
    performance_profile,
    probability_of_improvement,
)
from deniednav.analysis.page import Page
from deniednav.analysis.results import load_results
from deniednav.analysis.seed_stats import add_seed_statistics, entry_colours, seed_entries
from deniednav.analysis.seeds import seed_groups
from deniednav.analysis.studies import study_groups

from .fake_records import FakePolicy, write_study

TABLE = np.array(
    [
        [0.10, 0.55, 0.90, 0.20],
        [0.30, 0.50, 0.70, 0.00],
        [0.80, 0.45, 1.00, 0.15],
    ]
)
"""3 seeds (runs) x 4 evaluation zones (tasks) of success rates."""
OTHER = np.array([[0.05, 0.60, 0.60, 0.10], [0.20, 0.40, 0.65, 0.10], [0.30, 0.45, 0.95, 0.00]])
REPS = 20_000
TOL = 0.015
"""Monte-Carlo tolerance of a 95 % percentile bound at REPS resamples on these tables (scores in [0, 1])."""


def rliable_stratified_ci(scores, func, reps, rng, size=0.95):
    """A port of rliable.library's StratifiedBootstrap(...).conf_int(func, method="percentile"): each resample
    draws, for every task independently, run indices with replacement (update_indices: np.random.choice(num_runs,
    scores.shape)); the interval is the percentile pair of func over the resamples. ``func`` takes all resamples
    at once, ``(reps, runs, tasks)``."""
    runs, tasks = scores.shape
    indices = rng.choice(runs, (reps, runs, tasks), replace=True)
    stats = func(scores[indices, np.arange(tasks)])
    alpha = 100 * (1 - size) / 2
    return np.percentile(stats, alpha, axis=0), np.percentile(stats, 100 - alpha, axis=0)


def rliable_independent_ci(x, y, func, reps, rng, size=0.95):
    """A port of StratifiedIndependentBootstrap: X and Y each resampled like StratifiedBootstrap, independently."""
    xs = x[rng.choice(x.shape[0], (reps, *x.shape), replace=True), np.arange(x.shape[1])]
    ys = y[rng.choice(y.shape[0], (reps, *y.shape), replace=True), np.arange(y.shape[1])]
    stats = func(xs, ys)
    alpha = 100 * (1 - size) / 2
    return np.percentile(stats, alpha), np.percentile(stats, 100 - alpha)


def batched(metric):
    """rliable's (runs, tasks) metric over ``(reps, runs, tasks)`` resamples: the resample axis moved last, where
    rliable's reductions over axis 0 and scipy's along axis 0 leave it."""
    return lambda *arrays: metric(*(np.moveaxis(a, 0, -1) for a in arrays))


def batched_improvement(xs, ys):
    """rliable's probability_of_improvement of each resample: per task the Mann-Whitney U of X > Y over
    runs_x * runs_y, averaged over tasks."""
    per_task = [
        scipy.stats.mannwhitneyu(xs[:, :, t], ys[:, :, t], axis=1, alternative="greater").statistic
        / (xs.shape[1] * ys.shape[1])
        for t in range(xs.shape[2])
    ]
    return np.mean(per_task, axis=0)


def batched_iqm(resamples):
    """rliable's aggregate_iqm (trim_mean over all runs x tasks, axis=None) of each resample."""
    return scipy.stats.trim_mean(resamples.reshape(len(resamples), -1), proportiontocut=0.25, axis=1)


def test_mean_and_iqm_are_rliables_exactly():
    est = interval_estimates(TABLE, reps=100)
    assert est.mean == float(metrics.aggregate_mean(TABLE))
    assert est.iqm == float(metrics.aggregate_iqm(TABLE))
    middle = np.sort(TABLE, axis=None)[3:9]  # 12 scores, a quarter (3) cut from each end
    assert est.iqm == pytest.approx(middle.mean(), abs=1e-15)
    assert (est.runs, est.tasks, est.reps, est.confidence) == (3, 4, 100, 0.95)


def test_intervals_match_rliables_stratified_bootstrap():
    est = interval_estimates(TABLE, reps=REPS, seed=1)
    rng = np.random.default_rng(2)
    checks = (
        (batched(metrics.aggregate_mean), est.mean_ci, est.mean),
        (batched_iqm, est.iqm_ci, est.iqm),
    )
    for stat, ci, point in checks:
        low, high = rliable_stratified_ci(TABLE, stat, REPS, rng)
        assert ci == pytest.approx((low, high), abs=TOL)
        assert ci[0] < point < ci[1]
    # the stratification matters on this table: resampling whole seeds (rows) gives another interval
    iid_low = np.percentile(batched_iqm(TABLE[rng.choice(3, (REPS, 3))]), 2.5)
    assert abs(iid_low - est.iqm_ci[0]) > 3 * TOL


def test_intervals_are_seeded_and_shrink_with_confidence():
    assert interval_estimates(TABLE, reps=2000, seed=5) == interval_estimates(TABLE, reps=2000, seed=5)
    wide, narrow = interval_estimates(TABLE, reps=5000), interval_estimates(TABLE, reps=5000, confidence=0.5)
    assert wide.mean_ci[0] < narrow.mean_ci[0] < narrow.mean_ci[1] < wide.mean_ci[1]


def test_the_interval_collapses_to_the_point_when_all_seeds_agree():
    same = np.tile([0.25, 0.5, 1.0, 0.0], (3, 1))
    est = interval_estimates(same, reps=2000)
    assert est.mean_ci == pytest.approx((est.mean, est.mean), abs=1e-12)
    assert est.iqm_ci == pytest.approx((est.iqm, est.iqm), abs=1e-12)


def test_one_seed_gives_point_values_and_never_an_interval():
    est = interval_estimates(TABLE[:1])
    assert est.mean == float(metrics.aggregate_mean(TABLE[:1])) and est.iqm == float(metrics.aggregate_iqm(TABLE[:1]))
    assert est.mean_ci is None and est.iqm_ci is None and est.runs == 1 and est.reps == 0
    assert probability_of_improvement(TABLE[:1], OTHER).ci is None
    assert performance_profile(TABLE[:1], [0.5]).low is None


def test_probability_of_improvement_is_rliables_with_a_stratified_interval():
    result = probability_of_improvement(TABLE, OTHER, reps=REPS, seed=3)
    assert result.probability == float(metrics.probability_of_improvement(TABLE, OTHER))
    low, high = rliable_independent_ci(TABLE, OTHER, batched_improvement, REPS, np.random.default_rng(4))
    assert result.ci == pytest.approx((low, high), abs=0.02)
    assert (result.runs_x, result.runs_y, result.tasks) == (3, 3, 4)
    assert probability_of_improvement(TABLE, TABLE).probability == 0.5


def test_the_batched_improvement_is_the_mann_whitney_probability():
    rng = np.random.default_rng(0)
    for _ in range(20):
        x, y = rng.integers(0, 4, (3, 2)) / 4, rng.integers(0, 4, (2, 2)) / 4  # ties included
        assert float(improvement(x, y)) == pytest.approx(float(metrics.probability_of_improvement(x, y)), abs=1e-12)


def test_the_performance_profile_is_rliables_score_distribution():
    taus = np.linspace(0.0, 1.0, 11)
    profile = performance_profile(TABLE, taus, reps=REPS, seed=6)
    assert profile.fraction == pytest.approx([np.mean(t < TABLE) for t in taus], abs=0)
    profile_of = lambda s: (s[..., None] > taus).mean(axis=(1, 2))  # noqa: E731  (rliable's score_distributions)
    low, high = rliable_stratified_ci(TABLE, profile_of, REPS, np.random.default_rng(7))
    assert profile.low == pytest.approx(low, abs=TOL) and profile.high == pytest.approx(high, abs=TOL)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: interval_estimates(np.zeros((0, 4))), "at least one run"),
        (lambda: interval_estimates([0.5, 0.5]), "2-D"),
        (lambda: interval_estimates([[0.5, np.nan], [0.5, 0.5]]), r"\(run, task\) \(0, 1\) is nan"),
        (lambda: interval_estimates(TABLE, reps=0), "reps"),
        (lambda: interval_estimates(TABLE, confidence=95), "confidence"),
        (lambda: probability_of_improvement(TABLE, OTHER[:, :3]), "same tasks, got 4 and 3"),
        (lambda: performance_profile(TABLE, []), "taus"),
    ],
)
def test_bad_input_is_a_clear_error(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_group_scores_are_seeds_by_common_zones():
    summary = pd.DataFrame(
        {
            "policy_id": ["a", "a", "a", "b", "b"],
            "eval_zone": [0.0, 3.0, 5.0, 0.0, 3.0],
            "success_mean": [0.1, 0.2, 0.3, 0.4, 0.5],
        }
    )
    scores, zones = group_scores(summary, ["b", "a"])
    assert zones == (0.0, 3.0) and scores.tolist() == [[0.4, 0.5], [0.1, 0.2]]
    with pytest.raises(ValueError, match=r"no rows of \['c'\]"):
        group_scores(summary, ["a", "c"])
    with pytest.raises(ValueError, match="no column 'spl_mean'"):
        group_scores(summary, ["a"], metric="spl")
    with pytest.raises(ValueError, match="several rows"):
        group_scores(pd.concat([summary, summary.iloc[:1]]), ["a"])


def test_seed_grouping_of_a_fixed_policies_table():
    def policy(pid, seed, algo="ppo", lr=3e-4):
        config = {"algo": algo, "env": {"modality": "lidar"}, "params": {"learning_rate": lr}, "seed": seed}
        return {"policy_id": pid, "train_seed": seed, "train_config": json.dumps(config)}

    table = pd.DataFrame(
        [
            policy("ppo", 0),
            policy("ppo-s1", 1),
            policy("ppo-s2", 2),
            policy("ppo-lr", 1, lr=1e-3),  # another learning rate
            policy("td3", 0, algo="td3"),  # alone: one seed
            policy("td3-x", -1, algo="td3"),  # seed unknown
        ]
    )
    assert seed_groups(table) == {"ppo": ["ppo", "ppo-s1", "ppo-s2"]}


SEEDS = (
    FakePolicy("ppo-z0", seed=0, episodes=7, repeats=1),
    FakePolicy("ppo-z0-s1", seed=1, episodes=5, repeats=1),
    FakePolicy("ppo-z0-s2", seed=2, episodes=6, repeats=1),
    FakePolicy("ppo-z3", seed=0, episodes=4, repeats=1, train_lidar_zone=3.0),
    FakePolicy("ppo-z3-s1", seed=1, episodes=3, repeats=1, train_lidar_zone=3.0),
    FakePolicy("td3-z0", algo="td3", seed=0, episodes=4, repeats=1),
)
"""Two seed groups (PPO clean, 3 seeds; PPO on 3x3 zones, 2 seeds) and a one-seed TD3, at zones 0 and 3."""


@pytest.fixture(scope="module")
def seeded(tmp_path_factory):
    return load_results(write_study(tmp_path_factory.mktemp("agg"), SEEDS))


def test_the_section_shows_the_groups_numbers_and_one_seed_as_one_seed(seeded, tmp_path):
    page = Page(tmp_path, "figs")
    add_seed_statistics(page, seeded, colors={"ppo-z0": "#123456"}, reps=2000)
    md = "\n\n".join(page.md_parts)
    assert "## Results across seeds" in md and "### Across seeds: Lidar noise study" in md
    summary = study_groups(seeded.summary)[0].summary
    scores, _ = group_scores(summary, ["ppo-z0", "ppo-z0-s1", "ppo-z0-s2"])
    est = interval_estimates(scores[:, [1]], reps=2000)
    cell = f"{100 * est.mean:.1f} [{100 * est.mean_ci[0]:.1f}, {100 * est.mean_ci[1]:.1f}]"
    assert f"| ppo, trained clean | 3 | 3x3 | {cell} | {cell} |" in md  # 3 seeds: the IQM trims nothing
    td3 = scores_of(summary, "td3-z0")
    assert f"| td3, trained clean | 1 | clean | {100 * td3[0]:.1f} (1 seed) |" in md
    assert "95 % stratified-bootstrap CI across 2 or 3 training seeds, 2000 resamples" in md
    zoned, _ = group_scores(summary, seed_groups(seeded.policies)["ppo-z3"])
    p = probability_of_improvement(zoned, scores, reps=2000)
    assert "ppo, trained on 3x3 m zones (2 seeds) vs ppo, trained clean (3 seeds)" in md
    assert f"| all zones (clean, 3x3) | {p.probability:.2f} [{p.ci[0]:.2f}, {p.ci[1]:.2f}] |" in md
    assert {"seeds_intervals_Lidar_noise_study.png", "seeds_profile_Lidar_noise_study.png"} <= {
        f.name for f in page.written
    }


def scores_of(summary, policy_id):
    return summary[summary["policy_id"] == policy_id].sort_values("eval_zone")["success_mean"].to_numpy()


def test_entries_label_by_algorithm_and_regime(seeded):
    entries = seed_entries(study_groups(seeded.summary)[0].summary, seed_groups(seeded.policies))
    assert [(e.label, e.seeds) for e in entries] == [
        ("ppo, trained clean", 3),
        ("td3, trained clean", 1),
        ("ppo, trained on 3x3 m zones", 2),
    ]


def test_no_section_without_a_seed_group(lidar_root, tmp_path):
    page = Page(tmp_path, "figs")
    add_seed_statistics(page, load_results(lidar_root))
    assert page.md_parts == [] and page.written == []


def test_a_seed_group_takes_the_colour_of_its_mean_bars_not_of_its_lowest_seed(seeded):
    summary = study_groups(seeded.summary)[0].summary
    entries = seed_entries(summary, seed_groups(seeded.policies))
    group = next(e for e in entries if e.seeds == 3)
    single = next(e for e in entries if e.seeds == 1)
    page = {group.name: "#000001", f"{group.name} (mean of 3 seeds)": "#000002", single.name: "#000003"}
    colours = entry_colours(entries, page)
    assert colours[group.name] == "#000002" and colours[single.name] == "#000003"
