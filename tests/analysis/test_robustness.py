"""Robustness measures on hand-made episode and step frames whose expected values are worked out by hand."""

import json
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from deniednav.analysis.report import write_report
from deniednav.analysis.robustness import ROBUSTNESS_HEADER, format_robustness, relative_success_curves
from deniednav.evaluation.records import EPISODE_COLUMNS, STEP_COLUMNS
from deniednav.evaluation.robustness import (
    blind_driving,
    blind_driving_per_episode,
    collisions_by_place,
    paired_success,
    robustness_table,
    success_auc,
)

from .fake_records import LIDAR_STUDY, write_study

S, C, T = "SUCCESS", "COLLISION", "TIMEOUT"


def episode(**values: object) -> dict[str, object]:
    """One episodes.parquet row of policy ``p`` on the td3 map, Lidar denied; ``values`` override any column."""
    row: dict[str, object] = {
        "policy_id": "p",
        "algo": "ppo",
        "modality": "lidar",
        "preset": "cpu",
        "train_steps": 1000,
        "train_seed": 0,
        "learning_rate": 3e-4,
        "train_map": "td3",
        "train_goal": "random",
        "train_lidar_zone": 0.0,
        "train_camera_zone": 0.0,
        "train_goal_zone": 0.0,
        "train_config": "",
        "eval_map": "td3",
        "eval_goal": "random",
        "zone_placement": "random",
        "denied": "lidar",
        "eval_zone": 0.0,
        "lidar_effect": "gaussian",
        "camera_effect": "blackout",
        "goal_effect": "goal_noise",
        "eval_config": "{}",
        "spec_seed": 0,
        "repeat": 0,
        "episode": 0,
        "episode_seed": 0,
        "outcome": S,
        "steps": 5,
        "return": 0.0,
        "path_length": 1.0,
        "straight_line": 1.0,
        "spl": 0.0,
        "steps_in_lidar_zone": 0,
        "steps_in_camera_zone": 0,
        "steps_in_goal_zone": 0,
        "collision_in_zone": False,
        "start_x": 0.0,
        "start_y": 0.0,
        "start_yaw": 0.0,
        "goal_x": 5.0,
        "goal_y": 0.0,
        "lidar_zone": 0.0,
        "lidar_zone_x": 0.0,
        "lidar_zone_y": 0.0,
        "camera_zone": 0.0,
        "camera_zone_x": 0.0,
        "camera_zone_y": 0.0,
        "goal_zone": 0.0,
        "goal_zone_x": 0.0,
        "goal_zone_y": 0.0,
    }
    assert set(values) <= set(row)
    return {**row, **values}


def episodes_of(outcomes: dict[tuple[float, int], str], **values: object) -> list[dict[str, object]]:
    """Rows from ``{(eval_zone, repeat): "SSCT"}``: one episode per letter, indexed in order."""
    letters = {"S": S, "C": C, "T": T}
    return [
        episode(eval_zone=zone, repeat=repeat, episode=e, outcome=letters[o], **values)
        for (zone, repeat), text in outcomes.items()
        for e, o in enumerate(text)
    ]


def frame(rows: list[dict[str, object]]) -> pd.DataFrame:
    out = pd.DataFrame(rows)
    assert list(out.columns) == list(EPISODE_COLUMNS)
    return out


PAIRING = {(0.0, 0): "SSST", (3.0, 0): "SCTS", (0.0, 1): "SSTT", (3.0, 1): "SSST"}
"""Repeat 0: denied 2/4, clean 3/4, relative 2/3, and only episode 0 of the 3 clean successes is kept: 1/3.
Repeat 1: denied 3/4, clean 2/4, relative 3/2, both clean successes kept: 1."""


def test_relative_success_and_kept_are_computed_per_repeat_on_paired_episodes():
    rows = frame(episodes_of(PAIRING)).sample(frac=1.0, random_state=3)  # pairing must not depend on row order
    (out,) = paired_success(rows).to_dict("records")
    assert out["eval_zone"] == 3.0 and out["repeats"] == 2 and out["episodes"] == 8
    assert out["success_denied_mean"] == pytest.approx(0.625) and out["success_clean_mean"] == pytest.approx(0.625)
    assert out["relative_success_mean"] == pytest.approx((2 / 3 + 3 / 2) / 2)
    assert out["relative_success_se"] == pytest.approx((3 / 2 - 2 / 3) / 2)  # two values: std / sqrt 2 = |a - b| / 2
    assert out["kept_mean"] == pytest.approx((1 / 3 + 1) / 2)
    assert out["kept_se"] == pytest.approx((1 - 1 / 3) / 2)


def test_no_clean_success_makes_relative_success_undefined_and_one_repeat_has_no_spread():
    out = paired_success(frame(episodes_of({(0.0, 0): "CT", (3.0, 0): "SC"}))).iloc[0]
    assert out["success_denied_mean"] == 0.5 and out["success_clean_mean"] == 0.0
    assert np.isnan(out["relative_success_mean"]) and np.isnan(out["kept_mean"])
    assert out["success_denied_se"] == 0.0


def test_conditions_without_a_clean_evaluation_or_another_episode_set_are_left_out():
    rows = [
        *episodes_of(PAIRING),
        *episodes_of({(3.0, 0): "SS"}, eval_map="empty"),
        *episodes_of({(0.0, 0): "SS", (3.0, 0): "SS"}, policy_id="q", spec_seed=1),
    ]
    rows[-1]["spec_seed"] = 2  # q's denied episodes come from another spec seed: other spawns, no twin
    rows[-2]["spec_seed"] = 2
    out = paired_success(frame(rows))
    assert list(out["policy_id"]) == ["p"] and list(out["eval_map"]) == ["td3"]


def test_episodes_that_cannot_be_paired_are_an_error():
    rows = frame(episodes_of({(0.0, 0): "SS", (3.0, 0): "SS"}))
    rows.loc[1, "episode"] = 0
    with pytest.raises(ValueError, match="cannot be paired"):
        paired_success(rows)


def test_success_auc_is_the_trapezoid_over_the_zone_sides_divided_by_the_largest():
    # repeat 0: success 1, 1/2, 0 at sides 0, 2, 6 -> (2 * 3/4 + 4 * 1/4) / 6 = 5/12
    # repeat 1: success 1, 1, 1/2                   -> (2 * 1 + 4 * 3/4) / 6 = 10/12
    curve = {(0.0, 0): "SS", (2.0, 0): "SC", (6.0, 0): "CT", (0.0, 1): "SS", (2.0, 1): "SS", (6.0, 1): "ST"}
    always = episodes_of({(0.0, 0): "S", (5.0, 0): "S"}, policy_id="q")
    out = success_auc(frame([*episodes_of(curve), *always])).set_index("policy_id")
    assert out.loc["p", "auc_mean"] == pytest.approx((5 / 12 + 10 / 12) / 2)
    assert out.loc["p", "auc_se"] == pytest.approx((10 / 12 - 5 / 12) / 2)
    assert out.loc["p", "largest_zone"] == 6.0 and out.loc["p", "repeats"] == 2
    assert out.loc["q", "auc_mean"] == 1.0


def test_success_auc_skips_curves_without_a_clean_side_and_repeats_missing_a_side():
    # p's repeat 0: success 1, 1/2, 0 at sides 0, 2, 4 -> (2 * 3/4 + 2 * 1/4) / 4 = 1/2; its repeat 1 lacks side 2
    rows = [
        *episodes_of({(0.0, 0): "SS", (2.0, 0): "SC", (4.0, 0): "CC", (0.0, 1): "SS", (4.0, 1): "SS"}),
        *episodes_of({(2.0, 0): "S", (4.0, 0): "S"}, policy_id="q"),
    ]
    out = success_auc(frame(rows))
    assert list(out["policy_id"]) == ["p"]
    assert out.iloc[0]["repeats"] == 1 and out.iloc[0]["auc_mean"] == pytest.approx(0.5)


def test_collisions_inside_and_outside_zones_and_the_risky_safe_split():
    rows = episodes_of({(0.0, 0): "CCCCC", (3.0, 0): "CCCTS", (3.0, 1): "SSSSS"})
    for row in rows:
        row["collision_in_zone"] = row["eval_zone"] == 3.0 and row["episode"] in (0, 1)
    (out,) = collisions_by_place(frame(rows)).to_dict("records")  # zone 0 is not a denial condition
    assert out["eval_zone"] == 3.0 and out["episodes"] == 10
    assert out["crash_in_zone_mean"] == pytest.approx((2 / 5 + 0) / 2)
    assert out["crash_outside_mean"] == pytest.approx((1 / 5 + 0) / 2)
    # repeat 0 failed 4 times, crashing 3 of them; repeat 1 never failed, so only repeat 0 defines the split
    assert out["risky_mean"] == pytest.approx(3 / 4) and out["safe_mean"] == pytest.approx(1 / 4)
    assert out["risky_se"] == 0.0


X = (0.5, 1.0, 2.0, 4.0, 4.5)
"""A straight path along y = 0 from the spawn at x = 0: step displacements 0.5, 0.5, 1, 2, 0.5."""
LIDAR_IN = (True, False, True, False, False)
CAMERA_IN = (False, True, False, True, True)


def steps_rows(
    policy_id: str, x, lidar, camera, dist=None, zone: float = 3.0, e: int = 0, repeat: int = 0, goal=None
) -> list:
    """steps.parquet rows of one episode along y = 0; ``dist`` defaults to 5 - x (the goal at x = 5), ``goal``
    (inside the goal zone) to never."""
    dist = dist if dist is not None else [5.0 - v for v in x]
    goal = goal if goal is not None else [False] * len(x)
    return [
        {
            "policy_id": policy_id,
            "eval_zone": zone,
            "repeat": repeat,
            "episode": e,
            "step": k + 1,
            "x": x[k],
            "y": 0.0,
            "yaw": 0.0,
            "v": 0.5,
            "w": 0.0,
            "reward": 0.0,
            "in_lidar_zone": lidar[k],
            "in_camera_zone": camera[k],
            "in_goal_zone": goal[k],
            "dist_to_goal": dist[k],
        }
        for k in range(len(x))
    ]


@pytest.mark.parametrize(("denied", "distance"), [("lidar", 0.5 + 1.0), ("camera", 0.5 + 2.0 + 0.5), ("both", 4.5)])
def test_blind_distance_sums_the_steps_that_end_inside_the_denied_zone(denied, distance):
    episodes = frame([episode(eval_zone=3.0, denied=denied, outcome=T)])
    steps = pd.DataFrame(steps_rows("p", X, LIDAR_IN, CAMERA_IN)[::-1])  # matched by step number, not row order
    assert list(steps.columns) == list(STEP_COLUMNS)
    (out,) = blind_driving_per_episode(episodes, steps).to_dict("records")
    assert out["blind_distance"] == pytest.approx(distance)  # step 1 is measured from the spawn


def test_recovery_steps_count_one_recovered_and_one_unrecovered_exit():
    inside = (True, True, False, False, False, True, False, True)
    dist = (3.0, 2.9, 2.85, 2.8, 2.7, 2.6, 2.65, 2.6)
    # exit at step 3 (2.85): 2.75 or less first at step 5 -> 2 steps; exit at step 7 (2.65): never 2.55 -> lost.
    # It ends inside, and episode 1 starts outside: that is no exit (a new episode starts at the spawn)
    steps = pd.DataFrame(
        [
            *steps_rows("p", [0.1 * k for k in range(1, 9)], inside, [False] * 8, dist),
            *steps_rows("p", [0.2, 0.4], [False] * 2, [True] * 2, [3.0, 2.0], e=1),
        ]
    )
    episodes = frame(
        [
            episode(eval_zone=3.0, outcome=T),
            episode(eval_zone=3.0, episode=1, outcome=S),
            episode(eval_zone=0.0, outcome=S),
        ]
    )
    per = blind_driving_per_episode(episodes, steps).set_index("episode")
    assert per.loc[0, "exits"] == 2 and per.loc[0, "recovered"] == 1 and per.loc[0, "recovery_steps"] == 2
    assert per.loc[1, "exits"] == 0 and per.loc[1, "blind_distance"] == 0.0
    (out,) = blind_driving(episodes, steps).to_dict("records")
    assert out["exits"] == 2 and out["recovery_steps"] == 2.0 and out["recovered_share"] == 0.5
    assert out["blind_distance"] == pytest.approx(4 * 0.1 / 2)  # steps 1, 2, 6, 8 inside; mean of 2 episodes


def test_the_table_joins_the_measures_and_formats_them():
    # every denied episode drives X: blind 0.5 + 1.0; exits at steps 2 (4.0 m to go) and 4 (1.0 m), each
    # followed by a step that brings the goal at least 0.1 m closer (3.0 m, 0.5 m): recovered in 1 step
    steps = pd.DataFrame(
        [
            row
            for repeat in (0, 1)
            for e in range(4)
            for row in steps_rows("p", X, LIDAR_IN, CAMERA_IN, e=e, repeat=repeat)
        ]
    )
    table = robustness_table(frame(episodes_of(PAIRING)), steps)
    assert len(table) == 1 and table.iloc[0]["algo"] == "ppo"
    (cells,) = format_robustness(table).rows
    named = dict(zip(ROBUSTNESS_HEADER, cells, strict=True))
    assert named["relative success [% of clean]"] == f"{100 * 13 / 12:.1f} ± {100 * 5 / 12:.1f}"
    assert named["clean successes kept [%]"] == "66.7 ± 33.3"
    assert named["success AUC"] == "0.625 ± 0.000"  # both repeats: (clean + denied) / 2 = (3/4 + 1/2) / 2
    assert named["failures: crash / timeout [%]"] == "25 / 75"  # repeat 0: one crash of two failures; 1: none of one
    assert named["blind distance [m]"] == "1.50" and named["steps to recover"] == "1.0"
    assert named["exits recovered"] == "16 of 16 (100 %)" and named["episodes"] == "8 (2 repeats)"
    assert named["training regime"] == "trained clean" and named["eval zone [m]"] == "3x3"
    # the cell counts exits, never "<percent> of <count>"
    cells = [
        dict(zip(ROBUSTNESS_HEADER, r, strict=True))["exits recovered"]
        for r in format_robustness(
            pd.concat([table.assign(exits=7, recovered_share=3 / 7), table.assign(exits=0, recovered_share=np.nan)])
        ).rows
    ]
    assert cells == ["3 of 7 (43 %)", "no exits"]


def test_the_figure_draws_one_relative_success_line_per_policy():
    rows = [*episodes_of(PAIRING), *episodes_of({(0.0, 0): "SS", (3.0, 0): "SC", (5.0, 0): "CC"}, policy_id="q")]
    table = robustness_table(frame(rows), pd.DataFrame(columns=list(STEP_COLUMNS)))
    (ax,) = relative_success_curves(table).axes
    lines = {c.get_label(): c.lines[0] for c in ax.containers if c.lines[0].get_gid() == "relative-success"}
    assert set(lines) == {"p", "q"}
    np.testing.assert_allclose(lines["q"].get_xdata(), [3.0, 5.0])
    np.testing.assert_allclose(lines["q"].get_ydata(), [0.5, 0.0])
    np.testing.assert_allclose(lines["p"].get_ydata(), [13 / 12])


def section(md: str) -> str:
    start = md.index("## Robustness under denial")
    return md[start : md.index("\n## ", start + 1)]


def test_the_report_has_a_robustness_section_after_the_success_sections(lidar_root, tmp_path):
    html_path, md_path = write_report(lidar_root, tmp_path / "r.html")
    md = md_path.read_text()
    assert md.index("## Success vs evaluation zone size") < md.index("## Robustness under denial")
    assert md.index("## Robustness under denial") < md.index("## Training curves")
    part = section(md)
    assert "relative success [% of clean]" in part and "robustness_Lidar_noise_study.png" in part
    assert sum(line.startswith("| ppo-") or line.startswith("| td3-") for line in part.splitlines()) == 3
    assert "Robustness under denial" in html_path.read_text()


@pytest.mark.parametrize("zones", [(3.0, 7.0), (0.0,)])
def test_no_robustness_section_without_a_clean_and_a_denied_evaluation(zones, tmp_path):
    root = write_study(tmp_path / "res", (replace(LIDAR_STUDY[0], zones=zones, repeats=1),))
    html_path, md_path = write_report(root, tmp_path / "r.html")
    assert "Robustness under denial" not in md_path.read_text()
    assert "Robustness under denial" not in html_path.read_text()
    assert not list((tmp_path / "r_figures").glob("robustness_*"))


GOAL_IN = (False, False, True, True, False)
"""Inside the goal zone after steps 3 and 4 (displacements 1 and 2), outside the Lidar and camera zones' steps."""


def test_blind_distance_and_recovery_follow_the_goal_zone_when_the_goal_vector_is_denied():
    episodes = frame([episode(eval_zone=3.0, denied="goal", outcome=T)])
    steps = pd.DataFrame(steps_rows("p", X, LIDAR_IN, CAMERA_IN, goal=GOAL_IN))
    (out,) = blind_driving_per_episode(episodes, steps).to_dict("records")
    assert out["blind_distance"] == pytest.approx(1.0 + 2.0)  # the Lidar and camera flags do not count
    assert out["exits"] == 1 and out["recovered"] == 0  # it leaves the zone on its last step


def test_goal_denied_steps_need_the_goal_zone_flag():
    episodes = frame([episode(eval_zone=3.0, denied="goal", outcome=T)])
    steps = pd.DataFrame(steps_rows("p", X, LIDAR_IN, CAMERA_IN)).drop(columns="in_goal_zone")
    with pytest.raises(ValueError, match=r"the steps lack the column\(s\) \['in_goal_zone'\]"):
        blind_driving_per_episode(episodes, steps)
    lidar = frame([episode(eval_zone=3.0, outcome=T)])  # a Lidar-denied episode does not need it
    assert blind_driving_per_episode(lidar, steps)["blind_distance"].tolist() == [pytest.approx(1.5)]


def test_a_goal_denied_table_counts_crashes_in_the_goal_zone_and_names_the_training_regime():
    config = json.dumps(
        {"env": {"goal_zone": 5.0, "goal_effect": "goal_freeze"}, "steps": 1000, "curriculum_steps": 500}
    )
    policy = {"denied": "goal", "goal_effect": "goal_noise", "train_goal_zone": 5.0, "train_config": config}
    rows = episodes_of({(0.0, 0): "SSSS", (3.0, 0): "CCST"}, **policy)
    for r in rows:
        r["collision_in_zone"] = r["eval_zone"] == 3.0 and r["episode"] == 0  # one crash inside the goal zone
        r["goal_zone"] = r["eval_zone"]
    steps = pd.DataFrame([row for e in range(4) for row in steps_rows("p", X, LIDAR_IN, CAMERA_IN, e=e, goal=GOAL_IN)])
    table = robustness_table(frame(rows), steps)
    (cells,) = format_robustness(table).rows
    named = dict(zip(ROBUSTNESS_HEADER, cells, strict=True))
    assert named["crash in zone [%]"] == "25.0 ± 0.0" and named["crash outside [%]"] == "25.0 ± 0.0"
    assert named["blind distance [m]"] == "3.00" and named["relative success [% of clean]"] == "25.0 ± 0.0"
    assert named["training regime"] == "trained on 5x5 m goal_freeze zones, grown over the first 50 % of steps"
