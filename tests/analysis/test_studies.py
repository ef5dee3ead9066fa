"""Splitting results into the paper's studies: evaluation groups and their titles, learning-rate sets."""

from dataclasses import replace

import numpy as np

from deniednav.analysis.results import load_results
from deniednav.analysis.studies import lr_studies, regime_title, study_groups

from .fake_records import CAMERA_EMPTY, LIDAR_STUDY, LR_STUDY, write_study


def test_a_lidar_study_alone_is_plainly_titled(lidar_root):
    groups = study_groups(load_results(lidar_root).summary)
    assert [g.title for g in groups] == ["Lidar noise study"]
    assert len(groups[0].summary) == 6


def test_camera_groups_name_their_map(tmp_path):
    write_study(tmp_path, (CAMERA_EMPTY, replace(CAMERA_EMPTY, policy_id="cam-main", eval_map="td3",
                                                 zone_placement="random")))  # fmt: skip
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
