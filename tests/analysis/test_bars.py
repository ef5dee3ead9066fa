"""success_bars: one bar per summary row, heights and error bars from the summary, one panel per regime."""

import numpy as np
import pandas as pd
import pytest
from matplotlib.container import BarContainer

from deniednav.analysis.bars import success_bars
from deniednav.analysis.results import load_results
from deniednav.analysis.studies import regime

from .fake_records import FakePolicy, write_study

GRID = tuple(
    FakePolicy(f"{algo}-z{int(zone)}", algo=algo, train_lidar_zone=zone, zones=(0.0, 3.0, 7.0))
    for algo in ("ppo", "td3")
    for zone in (0.0, 3.0)
)
"""2 regimes x 3 eval zones x 2 algorithms."""


@pytest.fixture(scope="module")
def summary(tmp_path_factory):
    return load_results(write_study(tmp_path_factory.mktemp("grid"), GRID)).summary


def bars(fig):
    return [(ax, c) for ax in fig.axes for c in ax.containers if isinstance(c, BarContainer)]


def test_one_bar_and_one_error_bar_per_panel_zone_and_series(summary):
    fig = success_bars(summary)
    assert len(fig.axes) == 2
    patches = [p for _, c in bars(fig) for p in c.patches]
    assert len(patches) == 2 * 3 * 2
    segments = [s for _, c in bars(fig) for s in c.errorbar.lines[2][0].get_segments()]
    assert len(segments) == len(patches)


def test_heights_and_error_bars_are_the_summary_means_and_standard_errors(summary):
    fig = success_bars(summary)
    for ax, container in bars(fig):
        trained = 0.0 if ax.get_title() == "trained clean" else 3.0
        rows = summary[(summary["policy_id"] == container.get_label()) & (summary["train_lidar_zone"] == trained)]
        rows = rows.sort_values("eval_zone")
        heights = [p.get_height() for p in sorted(container.patches, key=lambda p: p.get_x())]
        np.testing.assert_allclose(heights, rows["success_mean"])
        spans = [s[1, 1] - s[0, 1] for s in container.errorbar.lines[2][0].get_segments()]
        np.testing.assert_allclose(spans, 2 * rows["success_se"])
    assert summary["success_mean"].nunique() > 1  # the data can tell a wrong bar from a right one


def test_panels_are_titled_by_training_regime_and_ticks_by_eval_zone(summary):
    fig = success_bars(summary, title="Lidar noise study")
    assert [ax.get_title() for ax in fig.axes] == ["trained clean", "trained on 3x3 m zones"]
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ["clean", "3x3", "7x7"]
    assert fig.axes[0].get_ylim() == (0.0, 1.14)  # room above 100 % for the value labels
    assert fig.get_suptitle() == "Lidar noise study"
    # one legend entry (and colour) per policy: "ppo" would stand for two policies of two colours
    assert sorted(t.get_text() for t in fig.legends[0].get_texts()) == ["ppo-z0", "ppo-z3", "td3-z0", "td3-z3"]


def test_an_algorithm_with_one_policy_is_labelled_by_it(summary):
    clean = summary[summary["train_lidar_zone"] == 0]
    assert sorted(t.get_text() for t in success_bars(clean).legends[0].get_texts()) == ["ppo", "td3"]


def test_policies_sharing_an_algorithm_in_a_panel_are_labelled_by_id(summary):
    clean = summary[summary["train_lidar_zone"] == 0].copy()
    clean["algo"] = "ppo"
    labels = {c.get_label() for _, c in bars(success_bars(clean))}
    assert labels == {"ppo-z0", "td3-z0"}


def test_camera_denied_panels_use_the_camera_training_zone(summary):
    camera = summary.assign(denied="camera", train_camera_zone=summary["train_lidar_zone"], train_lidar_zone=5.0)
    assert set(camera.apply(regime, axis=1)) == {(0.0,), (3.0,)}
    assert [ax.get_title() for ax in success_bars(camera).axes] == ["trained clean", "trained on 3x3 m zones"]


def test_two_conditions_of_one_policy_at_one_zone_are_refused(summary):
    doubled = pd.concat([summary, summary.assign(eval_map="empty")])
    with pytest.raises(ValueError, match="several conditions"):
        success_bars(doubled)


def test_other_metrics_and_missing_columns(summary):
    fig = success_bars(summary, metric="collision")
    heights = sorted(p.get_height() for _, c in bars(fig) for p in c.patches)
    np.testing.assert_allclose(heights, sorted(summary["collision_mean"]))
    with pytest.raises(ValueError, match="lacks"):
        success_bars(summary.drop(columns="success_se"))


def test_a_label_means_one_policy_set_in_the_whole_figure(tmp_path):
    # two PPO policies trained clean (an LR pair) beside one PPO trained on 3x3 zones: all PPO bars are named by
    # policy, so that "ppo" does not stand for different things in different panels
    grid = (
        FakePolicy("ppo-a", algo="ppo", zones=(0.0, 3.0)),
        FakePolicy("ppo-b", algo="ppo", zones=(0.0, 3.0)),
        FakePolicy("ppo-z3", algo="ppo", train_lidar_zone=3.0, zones=(0.0, 3.0)),
        FakePolicy("td3-z3", algo="td3", train_lidar_zone=3.0, zones=(0.0, 3.0)),
    )
    fig = success_bars(load_results(write_study(tmp_path, grid)).summary)
    assert sorted(t.get_text() for t in fig.legends[0].get_texts()) == ["ppo-a", "ppo-b", "ppo-z3", "td3"]


def test_a_zero_bar_is_drawn_as_a_stub_with_its_value(tmp_path):
    grid = (
        FakePolicy("crasher", algo="ppo", zones=(0.0, 3.0), always="COLLISION"),
        FakePolicy("learner", algo="td3", zones=(0.0, 3.0)),
    )
    summary = load_results(write_study(tmp_path, grid)).summary
    fig = success_bars(summary)
    ax = fig.axes[0]
    fig.canvas.draw()
    (zero,) = [c for c in ax.containers if isinstance(c, BarContainer) and c.get_label() == "ppo"]
    assert [p.get_height() for p in zero.patches] == [0.0, 0.0]
    stubs = [p for p in ax.patches if p.get_gid() == "zero-bar"]
    assert len(stubs) == 2
    colour = zero.patches[0].get_facecolor()
    for stub in stubs:
        assert stub.get_visible() and stub.get_facecolor() == colour
        assert stub.get_window_extent().height >= 2  # pixels: a visible stub, not a hairline
    values = [t.get_text() for t in ax.texts if t.get_gid() == "bar-value"]
    learned = [f"{100 * v:.0f} %" for v in summary.loc[summary["algo"] == "td3", "success_mean"]]
    assert sorted(values) == sorted(["0 %", "0 %", *learned])
    # the stubs stand where the zero bars stand, none under the learner's bars
    np.testing.assert_allclose(sorted(s.get_x() for s in stubs), sorted(p.get_x() for p in zero.patches))
