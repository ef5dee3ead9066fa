"""Splitting results into the paper's studies: evaluation groups and their titles, learning-rate sets."""

import json
from dataclasses import replace

import numpy as np
import pytest

from deniednav.analysis.results import load_results
from deniednav.analysis.studies import lr_studies, regime, regime_label, regime_title, study_groups
from deniednav.analysis.tables import success_table

from .fake_records import CAMERA_EMPTY, LIDAR_STUDY, LR_STUDY, FakePolicy, write_study


def test_a_lidar_study_alone_is_plainly_titled(lidar_root):
    groups = study_groups(load_results(lidar_root).summary)
    assert [g.title for g in groups] == ["Lidar noise study"]
    assert len(groups[0].summary) == 6


def test_camera_groups_name_their_map(tmp_path):
    write_study(
        tmp_path, (CAMERA_EMPTY, replace(CAMERA_EMPTY, policy_id="cam-main", eval_map="td3", zone_placement="random"))
    )
    titles = [g.title for g in study_groups(load_results(tmp_path).summary)]
    assert titles == ["Camera denial study — empty map, static zone", "Camera denial study — main map"]


def test_lidar_groups_come_first(full_root):
    titles = [g.title for g in study_groups(load_results(full_root).summary)]
    assert titles == ["Lidar noise study", "Camera denial study — empty map, static zone"]


def test_regime_titles():
    assert regime_title((0.0,)) == "trained clean"
    assert regime_title((3.0,)) == "trained on 3x3 m zones"
    assert regime_title((0.0, 0.0)) == "trained clean"
    assert regime_title((3.0, 5.0)) == "trained on 3x3 m Lidar and 5x5 m camera zones"


def test_learning_rate_sets_need_two_rates_and_nothing_else_different(tmp_path, lidar_root, full_root):
    assert lr_studies(load_results(lidar_root).policies) == []
    (study,) = lr_studies(load_results(full_root).policies)
    assert list(study["policy_id"]) == ["ppo-lidar-lr3e-4", "ppo-lidar-z0", "ppo-lidar-lr3e-2"]
    other = replace(LR_STUDY[0], policy_id="other-n-steps", params={"n_steps": 8})
    write_study(tmp_path, (LIDAR_STUDY[0], other))
    assert lr_studies(load_results(tmp_path).policies) == []


def test_unknown_learning_rates_are_left_out(full_root):
    policies = load_results(full_root).policies
    policies.loc[policies["policy_id"] != "ppo-lidar-z0", "learning_rate"] = np.nan
    assert lr_studies(policies) == []


DROPOUT = "dropout(probability=0.5)"


def test_titles_name_an_effect_that_is_not_the_papers(tmp_path):
    write_study(
        tmp_path,
        (
            LIDAR_STUDY[0],
            FakePolicy("ppo-dropout", lidar_effect=DROPOUT, camera_effect="jpeg(quality=10)"),  # camera: irrelevant
            CAMERA_EMPTY,
            FakePolicy("ppo-jpeg", modality="camera", denied="camera", camera_effect="jpeg(quality=10)"),
            FakePolicy("ppo-gnss", denied="goal"),
            FakePolicy("fusion-gnss", modality="fusion", denied="goal", goal_effect="goal_freeze"),
        ),
    )
    titles = [g.title for g in study_groups(load_results(tmp_path).summary)]
    assert titles == [
        "Lidar noise study",  # the paper's effects first, with the paper's titles
        "Lidar denial study: dropout(probability=0.5)",
        "Camera denial study — empty map, static zone",
        "Camera denial study: jpeg(quality=10)",
        "GNSS denial study, fusion policies: goal_freeze",
        "GNSS denial study: goal_noise",  # the goal vector has no paper effect: always named
    ]


def test_groups_sharing_a_title_are_told_apart_only_by_what_differs(tmp_path):
    write_study(
        tmp_path,
        (
            LIDAR_STUDY[0],
            FakePolicy("ppo-jpeg", camera_effect="jpeg(quality=10)"),
            FakePolicy("ppo-static", train_goal="static"),
        ),
    )
    titles = [g.title for g in study_groups(load_results(tmp_path).summary)]
    assert titles == [
        "Lidar noise study — main map (random goal, camera effect blackout)",
        "Lidar noise study — main map (random goal, camera effect jpeg(quality=10))",
        "Lidar noise study — main map (static goal, camera effect blackout)",
    ]


def row(denied: str = "lidar", lidar: float = 0.0, camera: float = 0.0, goal: float = 0.0, env=None, **config):
    """A summary row of a policy trained on the given zone sides, with a training config when ``env`` is given."""
    text = json.dumps({"env": env, "steps": 1000, **config}) if env is not None else ""
    return {
        "denied": denied,
        "train_lidar_zone": lidar,
        "train_camera_zone": camera,
        "train_goal_zone": goal,
        "train_config": text,
    }


@pytest.mark.parametrize(
    ("values", "label"),
    [
        (row(), "trained clean"),
        (row(env={"lidar_effect": DROPOUT}, curriculum_steps=500), "trained clean"),  # no zone: nothing to say
        (row(lidar=3.0), "trained on 3x3 m zones"),  # no training config: the sides alone
        (row(lidar=3.0, env={"lidar_effect": "gaussian"}), "trained on 3x3 m zones"),
        (
            row(lidar=7.0, env={"lidar_effect": DROPOUT}, curriculum_steps=500),
            "trained on 7x7 m dropout(probability=0.5) zones, grown over the first 50 % of steps",
        ),
        (row(lidar=3.0, env={}, curriculum_steps=125), "trained on 3x3 m zones, grown over the first 12.5 % of steps"),
        (
            row(lidar=7.0, env={}, curriculum_steps=400, curriculum_start=300),
            "trained on 7x7 m zones, grown from 30 % to 70 % of steps",
        ),
        (row(lidar=3.0, env={"lidar_effect_std": 1.0}), "trained on 3x3 m gaussian(std=1) zones"),
        (row(lidar=3.0, env={"denial_preset": "glass_walls"}), "trained on 3x3 m glass_walls preset zones"),
        (row(lidar=3.0, env={"denial_preset": "sun_glare"}), "trained on 3x3 m zones"),  # a camera preset
        (
            row("camera", camera=3.0, env={"camera_effect": "jpeg(quality=10)"}),
            "trained on 3x3 m jpeg(quality=10) zones",
        ),
        (row("both", 3.0, 3.0, env={}), "trained on 3x3 m zones"),
        (
            row("both", 3.0, 3.0, env={"camera_effect": "jpeg(quality=10)"}),
            "trained on 3x3 m Lidar and 3x3 m jpeg(quality=10) camera zones",
        ),
        (row("goal", lidar=3.0), "trained clean"),  # the Lidar zone does not deny the goal vector
        (row("goal", goal=5.0), "trained on 5x5 m zones"),
        (row("goal", goal=5.0, env={}), "trained on 5x5 m goal_noise zones"),
        (row("goal", goal=5.0, env={"denial_preset": "gnss_jamming"}), "trained on 5x5 m gnss_jamming preset zones"),
    ],
)
def test_regime_labels_say_the_training_effect_and_curriculum(values, label):
    assert regime_label(values) == label


def test_the_goal_regime_is_the_training_goal_zone():
    assert regime(row("goal", lidar=3.0, goal=5.0)) == (5.0,)


def test_the_success_table_labels_regimes_from_the_training_config(tmp_path):
    trained = FakePolicy(
        "ppo-cur", lidar_effect=DROPOUT, train_lidar_zone=7.0, train_env={"lidar_effect": DROPOUT}, curriculum_steps=500
    )
    write_study(tmp_path, (LIDAR_STUDY[0], trained))
    cells = {r[0]: r[2] for r in success_table(load_results(tmp_path).summary).rows}
    assert cells == {
        "ppo-lidar-z0": "trained clean",
        "ppo-cur": "trained on 7x7 m dropout(probability=0.5) zones, grown over the first 50 % of steps",
    }
