"""Path plots: one line per episode from its spawn, one end marker per episode coloured by outcome, zones drawn."""

from dataclasses import replace

import matplotlib.patches as mpatches
import numpy as np
import pytest
from matplotlib.colors import to_hex

from deniednav.analysis.paths import path_panels, path_plot
from deniednav.analysis.results import load_results
from deniednav.analysis.style import OUTCOME_COLOURS

from .fake_records import CAMERA_EMPTY, FakePolicy, write_fake_results, write_study


@pytest.fixture(scope="module")
def results(full_root):
    return load_results(full_root)


def tagged(ax, gid):
    return [line for line in ax.lines if line.get_gid() == gid]


def paths(ax):
    """The path polylines, one per episode."""
    (collection,) = [c for c in ax.collections if c.get_gid() == "paths"]
    return collection.get_segments()


def dots(ax, outcome):
    return sum(len(line.get_xdata()) for line in tagged(ax, f"end-{outcome}"))


def test_one_path_per_episode_and_one_dot_per_ending(results):
    fig = path_plot(results.episodes, results.steps, "ppo-lidar-z3", 3.0)
    (ax,) = fig.axes
    eps = results.episodes
    chosen = eps[(eps["policy_id"] == "ppo-lidar-z3") & (eps["eval_zone"] == 3.0) & (eps["repeat"] == 0)]
    assert len(paths(ax)) == len(chosen) == 5
    counts = chosen["outcome"].value_counts()
    for outcome in ("SUCCESS", "COLLISION", "TIMEOUT"):
        assert dots(ax, outcome) == counts.get(outcome, 0)
    assert counts.get("SUCCESS", 0) > 0 and counts.get("COLLISION", 0) > 0
    assert to_hex(tagged(ax, "end-SUCCESS")[0].get_color()) == OUTCOME_COLOURS["SUCCESS"].lower()
    assert to_hex(tagged(ax, "end-COLLISION")[0].get_color()) == OUTCOME_COLOURS["COLLISION"].lower()
    assert f"{counts['SUCCESS']} success" in ax.get_title()


def test_a_path_starts_at_the_spawn_and_follows_every_step(results):
    fig = path_plot(results.episodes, results.steps, "td3-lidar-z0", 0.0)
    first = paths(fig.axes[0])[0]
    eps = results.episodes
    spawn = eps[(eps["policy_id"] == "td3-lidar-z0") & (eps["eval_zone"] == 0) & (eps["repeat"] == 0)].iloc[0]
    assert len(first) == spawn["steps"] + 1
    assert tuple(first[0]) == (spawn["start_x"], spawn["start_y"])
    st = results.steps
    on_path = st[
        (st["policy_id"] == "td3-lidar-z0")
        & (st["eval_zone"] == 0)
        & (st["repeat"] == 0)
        & (st["episode"] == spawn["episode"])
    ]
    np.testing.assert_allclose(first[1:], on_path.sort_values("step")[["x", "y"]])


def test_random_zones_are_drawn_each_and_a_static_zone_once(results):
    random_zones = path_plot(results.episodes, results.steps, "ppo-lidar-z0", 3.0).axes[0]
    (zones,) = [c for c in random_zones.collections if c.get_gid() == "lidar-zones"]
    assert len(zones.get_paths()) == 5
    static = path_plot(results.episodes, results.steps, CAMERA_EMPTY.policy_id, 3.0).axes[0]
    labelled = [p for p in static.patches if isinstance(p, mpatches.Rectangle) and p.get_label() == "camera zone"]
    assert len(labelled) == 1
    np.testing.assert_allclose(labelled[0].get_xy(), (-1.5, -1.5))
    clean = path_plot(results.episodes, results.steps, "ppo-lidar-z0", 0.0).axes[0]
    assert not [a for a in [*clean.patches, *clean.collections] if "zone" in str(a.get_label())]


def test_panels_one_per_eval_zone(results):
    fig = path_panels(results.episodes, results.steps, "ppo-lidar-z0")
    assert len(fig.axes) == 2
    assert [len(paths(ax)) for ax in fig.axes] == [5, 5]
    assert fig.axes[1].get_title().startswith("eval 3x3 m")


def test_two_maps_need_a_condition(tmp_path):
    write_study(tmp_path, (CAMERA_EMPTY,))
    write_fake_results(tmp_path / "main", replace(CAMERA_EMPTY, eval_map="td3", zone_placement="random"))
    r = load_results(tmp_path)
    with pytest.raises(ValueError, match="conditions"):
        path_plot(r.episodes, r.steps, CAMERA_EMPTY.policy_id, 0.0)
    fig = path_plot(r.episodes, r.steps, CAMERA_EMPTY.policy_id, 0.0, condition={"eval_map": "empty"})
    assert len(paths(fig.axes[0])) == 5
    with pytest.raises(ValueError, match="no episodes"):
        path_plot(r.episodes, r.steps, CAMERA_EMPTY.policy_id, 0.0, repeat=9)


def test_a_map_that_is_not_here_leaves_a_note(tmp_path):
    write_fake_results(tmp_path, replace(CAMERA_EMPTY, eval_map="elsewhere/room.toml"))
    r = load_results(tmp_path)
    ax = path_plot(r.episodes, r.steps, CAMERA_EMPTY.policy_id, 0.0).axes[0]
    assert any("not found" in t.get_text() for t in ax.texts)
    assert len(paths(ax)) == 5


def test_goal_zones_are_drawn_for_a_goal_denied_evaluation(tmp_path):
    write_study(tmp_path, (FakePolicy("ppo-gnss", denied="goal"),))
    r = load_results(tmp_path)
    ax = path_plot(r.episodes, r.steps, "ppo-gnss", 3.0).axes[0]
    (zones,) = [c for c in ax.collections if c.get_gid() == "goal-zones"]
    assert len(zones.get_paths()) == 5 and not [c for c in ax.collections if c.get_gid() == "lidar-zones"]


def test_every_spawn_and_goal_is_marked(results):
    fig = path_plot(results.episodes, results.steps, "ppo-lidar-z3", 3.0)
    (ax,) = fig.axes
    eps = results.episodes
    chosen = eps[(eps["policy_id"] == "ppo-lidar-z3") & (eps["eval_zone"] == 3.0) & (eps["repeat"] == 0)]
    (start,) = tagged(ax, "start")
    np.testing.assert_allclose(sorted(start.get_xdata()), sorted(chosen["start_x"]), atol=1e-6)  # rounded to um
    np.testing.assert_allclose(sorted(start.get_ydata()), sorted(chosen["start_y"]), atol=1e-6)
    (goal,) = tagged(ax, "goal")
    assert len(goal.get_xdata()) == len(chosen[["goal_x", "goal_y"]].drop_duplicates())
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "start" in labels and "goal" in labels
    # each path starts at its spawn marker
    np.testing.assert_allclose(sorted(p[0][0] for p in paths(ax)), sorted(start.get_xdata()), atol=1e-6)
