"""Training curves and the learning-rate figure: one line per run per panel, rolling means, log-x success."""

import numpy as np
import pandas as pd
import pytest

from deniednav.analysis.curves import MAX_POINTS, lr_curves, rolling_return, training_curves
from deniednav.analysis.results import load_results
from deniednav.analysis.studies import lr_studies


def log(n, start=-1.0, stop=1.0):
    return pd.DataFrame(
        {
            "step": np.arange(1, n + 1) * 10,
            "env": 0,
            "return": np.linspace(start, stop, n),
            "length": 20,
            "outcome": "SUCCESS",
        }
    )


def curves(ax):
    return [line for line in ax.lines if line.get_gid() == "curve"]


def test_one_line_per_run_in_each_panel():
    fig = training_curves({"lidar": {"a": log(50), "b": log(80), "c": log(30)}, "camera": {"d": log(40)}}, window=5)
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in visible] == ["lidar", "camera"]
    assert [len(curves(ax)) for ax in visible] == [3, 1]
    assert [line.get_label() for line in curves(visible[0])] == ["a", "b", "c"]


def test_a_flat_mapping_is_one_panel_and_empty_runs_are_left_out():
    fig = training_curves({"a": log(20), "empty": log(0)})
    assert len(fig.axes) == 1 and len(curves(fig.axes[0])) == 1
    with pytest.raises(ValueError, match="no training logs"):
        training_curves({})


def test_rolling_mean_and_thinning():
    frame = log(10)
    step, mean, std = rolling_return(frame, window=1)
    np.testing.assert_allclose(mean, frame["return"])
    np.testing.assert_allclose(std, 0.0)
    step, mean, _ = rolling_return(frame, window=3)
    assert mean[2] == pytest.approx(frame["return"][:3].mean())
    big = log(5 * MAX_POINTS + 3)
    step, mean, _ = rolling_return(big, window=100)
    assert len(step) <= MAX_POINTS + 1 and step[-1] == big["step"].iloc[-1]
    with pytest.raises(ValueError, match="window"):
        rolling_return(frame, window=0)


def test_lr_curves_colour_by_rate_and_plot_clean_success_on_log_x(full_root):
    results = load_results(full_root)
    studies = lr_studies(results.policies)
    fig = lr_curves(studies, results.training_logs, results.summary, window=5)
    top, bottom = fig.axes
    assert [line.get_label() for line in curves(top)] == ["lr 3e-04", "lr 3e-03", "lr 3e-02"]
    assert len({line.get_color() for line in curves(top)}) == 3
    assert bottom.get_xscale() == "log"
    (container,) = bottom.containers
    data_line = container.lines[0]
    np.testing.assert_allclose(data_line.get_xdata(), [3e-4, 3e-3, 3e-2])
    clean = results.summary[results.summary["eval_zone"] == 0].set_index("policy_id")
    means = clean.loc[list(studies[0]["policy_id"]), "success_mean"].to_numpy(dtype=float)
    np.testing.assert_allclose(np.asarray(data_line.get_ydata(), dtype=float), means)
    assert len(lr_curves(studies, results.training_logs).axes) == 1
