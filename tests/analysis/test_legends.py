"""Report figures with a suite's long policy ids: legends inside the saved figure and outside the axes, one colour
per policy in every figure, the user's study titles."""

from pathlib import Path

import matplotlib.colors as mcolors
import pandas as pd
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.container import BarContainer
from matplotlib.figure import Figure
from PIL import Image

from deniednav.analysis.bars import success_bars
from deniednav.analysis.curves import training_curves
from deniednav.analysis.paths import path_panels
from deniednav.analysis.report import report_colors, write_report
from deniednav.analysis.results import Results, load_results
from deniednav.analysis.robustness import relative_success_curves
from deniednav.analysis.studies import UserStudy, study_groups, suite_studies
from deniednav.analysis.style import PNG_DPI, POLICY_PALETTE, policy_colors, policy_style, save_figure, wrap_label
from deniednav.evaluation.robustness import robustness_table

from .fake_records import FakePolicy, write_study

LONG = "ppo-lidar-l{zone}-s{seed}-cur50000-o7f3a9c2e1d4b8a6f"
"""A suite-generated policy id: 40 characters and no spaces."""
POLICIES = (
    *(FakePolicy(LONG.format(zone=3, seed=s), seed=s, train_lidar_zone=3.0, zones=(0.0, 3.0)) for s in (0, 1)),
    FakePolicy(LONG.format(zone=0, seed=0), zones=(0.0, 3.0), always="COLLISION"),
    FakePolicy("td3-lidar-l0-s0-steps2000-lr3e-4-o99aa88bb77cc", algo="td3", zones=(0.0, 3.0)),
)


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Results:
    return load_results(write_study(tmp_path_factory.mktemp("long"), POLICIES))


def _inside(fig: Figure) -> None:
    """Every legend lies inside the figure's bounds and overlaps no axes (it is outside them)."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend() is not None)]
    assert legends
    box = fig.bbox
    for legend in legends:
        extent = legend.get_window_extent(renderer)
        assert extent.x0 >= box.x0 - 1 and extent.x1 <= box.x1 + 1, (extent, box)
        assert extent.y0 >= box.y0 - 1 and extent.y1 <= box.y1 + 1, (extent, box)
        for ax in fig.axes:
            if ax.get_visible():
                assert not extent.overlaps(ax.get_window_extent(renderer)), "a legend covers an axes"


def test_legends_of_long_policy_ids_stay_inside_every_figure(results):
    summary = results.summary
    colors = report_colors(results)
    _inside(success_bars(summary, colors=colors))
    _inside(relative_success_curves(robustness_table(results.episodes, results.steps), colors=colors))
    _inside(training_curves({"lidar": dict(results.training_logs)}, window=10, colors=colors))
    _inside(path_panels(results.episodes, results.steps, POLICIES[0].policy_id, colors=colors))


def test_the_saved_png_holds_the_whole_legend(results, tmp_path: Path):
    # a legend wider than the figure (one column of labels no wrap can shorten) grows the saved image
    fig = success_bars(results.summary)
    fig.legends[0].remove()
    ax = fig.axes[0]
    handles, labels = ax.get_legend_handles_labels()
    wide = fig.legend(handles, [label * 3 for label in labels], loc="outside lower center", ncols=len(labels))
    png = save_figure(fig, tmp_path / "bars")[1]
    renderer = FigureCanvasAgg(fig).get_renderer()
    needed = fig.get_tightbbox(renderer)
    assert wide.get_window_extent(renderer).width > fig.bbox.width  # the case that was cut off
    with Image.open(png) as image:
        assert image.width >= needed.width * PNG_DPI * 0.98


def test_one_policy_has_one_colour_in_every_figure(results):
    colors = report_colors(results)
    policy = POLICIES[3].policy_id
    bars = success_bars(results.summary, colors=colors)
    (bar,) = [c for ax in bars.axes for c in ax.containers if isinstance(c, BarContainer) and c.get_label() == "td3"]
    curves = training_curves({"lidar": dict(results.training_logs)}, window=10, colors=colors)
    (line,) = [ln for ln in curves.axes[0].get_lines() if ln.get_label() == wrap_label(policy)]
    frame = robustness_table(results.episodes, results.steps)
    robust = relative_success_curves(frame, colors=colors)
    (error_line,) = [c.lines[0] for c in robust.axes[0].containers if c.get_label() == "td3"]
    paths = path_panels(results.episodes, results.steps, policy, colors=colors)
    (collection,) = [c for c in paths.axes[0].collections if c.get_gid() == "paths"]
    expected = mcolors.to_rgb(colors[policy])
    assert mcolors.to_rgb(bar.patches[0].get_facecolor()) == expected
    assert mcolors.to_rgb(line.get_color()) == expected
    assert mcolors.to_rgb(error_line.get_color()) == expected
    assert mcolors.to_rgb(collection.get_edgecolor()[0]) == expected
    # and two policies never share it on this page
    assert len(set(colors.values())) == len(colors)


def test_policy_colours_are_deterministic_and_cycle_with_another_style():
    ids = [f"p{i:02d}" for i in range(len(POLICY_PALETTE) + 2)]
    colors = policy_colors(ids[::-1])
    assert colors == policy_colors(ids) and list(colors) == sorted(ids)
    assert colors["p00"] == POLICY_PALETTE[0] and colors[ids[len(POLICY_PALETTE)]] == POLICY_PALETTE[0]
    first, again = policy_style("p00", colors, 0), policy_style(ids[len(POLICY_PALETTE)], colors, 0)
    assert first["color"] == again["color"]
    assert (first["hatch"], first["linestyle"], first["marker"]) != (
        again["hatch"],
        again["linestyle"],
        again["marker"],
    )


def test_long_labels_wrap_at_dashes():
    wrapped = wrap_label(LONG.format(zone=3, seed=2))
    assert wrapped.replace("\n", "") == LONG.format(zone=3, seed=2)
    assert all(len(line) <= 28 for line in wrapped.split("\n")) and wrapped.count("\n") == 1
    assert wrap_label("ppo, mean of 3 seeds") == "ppo, mean of 3 seeds"
    assert "lr3e-4" in wrap_label("td3-lidar-l0-s0-steps2000-lr3e-4-o99aa88bb77cc").replace("\n", "|")


def test_a_suite_study_keeps_its_title(results):
    mine = UserStudy("curriculum", "My curriculum sweep", frozenset(p.policy_id for p in POLICIES[:3]))
    groups = study_groups(results.summary, [mine])
    assert [g.title for g in groups] == ["My curriculum sweep", "Lidar noise study"]
    assert groups[0].about == "Lidar noise study" and groups[1].about == ""
    assert set(groups[0].summary["policy_id"]) == set(mine.policies)
    assert set(groups[1].summary["policy_id"]) == {POLICIES[3].policy_id}
    # without a title, the paper's
    assert [g.title for g in study_groups(results.summary, [UserStudy("x", "", mine.policies)])] == [
        "Lidar noise study"
    ]


def test_suite_studies_read_the_policies_of_each_study_off_the_index():
    jobs = pd.DataFrame(
        {
            "kind": ["train", "train", "evaluate", "train"],
            "name": ["a", "b", "a-main", "c"],
            "studies": ["one", "one,two", "one", "two"],
        }
    )
    studies = suite_studies([{"name": "one", "title": "First"}, {"name": "two"}], jobs)
    assert studies == [UserStudy("one", "First", frozenset({"a", "b"})), UserStudy("two", "", frozenset({"b", "c"}))]


def test_the_report_titles_a_suite_study_by_its_title_and_labels_clean(results, tmp_path):
    mine = UserStudy("curriculum", "My curriculum sweep", frozenset(p.policy_id for p in POLICIES[:3]))
    root = Path(results.sources[0]).parent
    _, md = write_report(root, tmp_path / "report.html", window=10, studies=[mine], path_policies=())
    text = md.read_text()
    assert "### My curriculum sweep" in text and "Evaluations: Lidar noise study." in text
    assert "### Robustness: My curriculum sweep" in text
    assert "0x0" not in text and "| clean |" in text
