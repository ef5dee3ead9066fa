"""Seed groups: policies that differ only in their training seed, their mean and spread, in the report."""

import numpy as np
import pytest

from deniednav.analysis.report import write_report
from deniednav.analysis.results import load_results
from deniednav.analysis.seeds import seed_groups, seed_labels, seed_table, with_seed_means
from deniednav.analysis.studies import study_groups

from .fake_records import FakePolicy, write_study

SEEDS = (
    FakePolicy("ppo-lidar-random-z0-500k", seed=0, episodes=7),
    FakePolicy("ppo-lidar-random-z0-500k-s1", seed=1, episodes=5),
    FakePolicy("ppo-lidar-random-z0-500k-s2", seed=2, episodes=6),
    FakePolicy("ppo-lr", seed=1, learning_rate=3e-4),  # another learning rate: not of the group
    FakePolicy("td3", algo="td3"),
)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return load_results(write_study(tmp_path_factory.mktemp("seeds"), SEEDS))


def test_policies_that_differ_only_in_seed_form_a_group(results):
    assert seed_groups(results.policies) == {
        "ppo-lidar-random-z0-500k": [
            "ppo-lidar-random-z0-500k",
            "ppo-lidar-random-z0-500k-s1",
            "ppo-lidar-random-z0-500k-s2",
        ]
    }


def test_the_group_row_is_the_mean_over_seeds_with_their_standard_deviation(results):
    groups = seed_groups(results.policies)
    summary = study_groups(results.summary)[0].summary
    seeded = with_seed_means(summary, groups)
    mean = seeded[seeded["policy_id"] == "ppo-lidar-random-z0-500k (mean of 3 seeds)"]
    assert len(mean) == summary["eval_zone"].nunique() and len(seeded) == len(summary) + len(mean)
    for row in mean.itertuples():
        members = summary[
            summary["policy_id"].isin(groups["ppo-lidar-random-z0-500k"]) & (summary["eval_zone"] == row.eval_zone)
        ]
        assert row.success_mean == pytest.approx(members["success_mean"].mean())
        assert row.success_se == pytest.approx(np.std(members["success_mean"], ddof=1))
        assert members["success_mean"].nunique() > 1  # the fake seeds differ, so the spread is not zero


def test_the_seed_table_lists_each_seed_in_order(results):
    groups = seed_groups(results.policies)
    table = seed_table(study_groups(results.summary)[0].summary, groups)
    assert table is not None and len(table.rows) == 2  # one per evaluation zone
    summary = results.summary
    first = summary[(summary["eval_zone"] == 0.0)].set_index("policy_id")["success_mean"]
    expected = ", ".join(f"{100 * first[p]:.1f}" for p in groups["ppo-lidar-random-z0-500k"])
    assert table.rows[0][2] == expected


def test_no_group_without_two_seeds(results):
    one = results.policies[results.policies["policy_id"].isin(["td3", "ppo-lr", "ppo-lidar-random-z0-500k"])]
    assert seed_groups(one) == {}


def test_the_report_draws_and_tabulates_the_seed_group(tmp_path):
    root = write_study(tmp_path / "results", SEEDS)
    html, md = write_report(root, tmp_path / "report.html")
    text = md.read_text()
    assert "(mean of 3 seeds)" not in text.split("## Success")[0]  # the overview lists real policies only
    assert "Across training seeds" in text and "ppo-lidar-random-z0-500k (3 seeds)" in text
    across = text.split("## Results across seeds")[1].split("\n## ")[0]  # after the success section, its own
    assert "| ppo-lidar-random-z0-500k | 3 | clean |" in across and "| td3, trained clean | 1 | clean |" in across
    assert "(1 seed)" in across and "seeds_intervals_Lidar_noise_study.png" in across


def test_the_bars_label_a_seed_group_by_seed_then_its_hatched_mean(results):
    from matplotlib.container import BarContainer

    from deniednav.analysis.bars import success_bars

    groups = seed_groups(results.policies)
    seeded = with_seed_means(study_groups(results.summary)[0].summary, groups)
    labels = seed_labels(seeded, groups)
    assert list(labels.values())[:4] == [
        "ppo-lidar-random-z0-500k, seed 0",
        "ppo-lidar-random-z0-500k, seed 1",
        "ppo-lidar-random-z0-500k, seed 2",
        "ppo-lidar-random-z0-500k, mean of 3 seeds ± sd",
    ]
    fig = success_bars(seeded, labels=labels)
    bars = [c for c in fig.axes[0].containers if isinstance(c, BarContainer)]
    hatched = [c.get_label() for c in bars if c.patches[0].get_hatch()]
    assert hatched == ["ppo-lidar-random-z0-500k, mean of 3 seeds ± sd"]
    assert [c.get_label() for c in bars][:4] == list(labels.values())[:4]  # in the labels' order


def test_unknown_seeds_curricula_and_clashing_names_are_not_seed_groups(tmp_path):
    policies = (
        FakePolicy("unknown-a", seed=-1),  # seed unknown (-1): never grouped, never hatched
        FakePolicy("unknown-b", seed=-1, algo="td3"),
        FakePolicy("ppo-c", seed=0, train_steps=2000),
        FakePolicy("ppo-c-cur", seed=1, train_steps=2000, curriculum_steps=500),  # another curriculum
        FakePolicy("ppo-x", seed=0, train_steps=3000),  # not of the group below, but its name is the group's
        FakePolicy("ppo-x-s1", seed=1, train_steps=4000),
        FakePolicy("ppo-x-s2", seed=2, train_steps=4000),
    )
    from matplotlib.container import BarContainer

    from deniednav.analysis.bars import success_bars

    results = load_results(write_study(tmp_path, policies))
    groups = seed_groups(results.policies)
    assert groups == {"ppo-x-s1": ["ppo-x-s1", "ppo-x-s2"]}
    seeded = with_seed_means(study_groups(results.summary)[0].summary, groups)
    fig = success_bars(seeded, labels=seed_labels(seeded, groups))
    bars = {
        c.get_label(): bool(c.patches[0].get_hatch()) for c in fig.axes[0].containers if isinstance(c, BarContainer)
    }
    assert len(bars) == len(policies) + 1  # every policy is drawn, and the one group's mean
    assert [label for label, hatched in bars.items() if hatched] == ["ppo-x-s1, mean of 2 seeds ± sd"]


def test_a_one_seed_group_is_never_given_a_spread(results):
    """A group handed in with one policy gets no mean row, no seed-table row and a plain label: one seed is shown
    as one seed, never with a spread across seeds."""
    summary = study_groups(results.summary)[0].summary
    one = {"td3": ["td3"]}
    assert len(with_seed_means(summary, one)) == len(summary)
    assert seed_table(summary, one) is None
    labels = seed_labels(summary, one)
    assert labels["td3"] == "td3" and not any("mean of" in label for label in labels.values())
