"""Suites as data: the paper suite's expansion at each budget, job ids, and suite files with bad values."""

import dataclasses
import json
import re
import subprocess
import sys

import pytest

from deniednav.suites.budgets import BUDGETS
from deniednav.suites.jobs import count_by_study, expand, job_id
from deniednav.suites.spec import Suite, TrainGrid, load_suite, load_suite_file

from ..support.tiny import TINY_SUITE as TINY

PAPER_COUNTS = {  # SPEC 7, study by study: (training jobs, evaluation jobs); a run shared by studies counts in each
    "modality": (3, 5),  # PPO Lidar; PPO camera static and random goal (+2 empty-map evaluations)
    "learning_rate": (16, 20),  # 4 rates x (TD3, PPO, RecurrentPPO on the Lidar, RecurrentPPO on the camera)
    "lidar_noise": (8, 8),  # TD3 and PPO x 4 training zones, each on the main map
    "camera_algorithms": (4, 8),  # 4 algorithms, each on the main and empty maps
    "camera_denial": (10, 20),  # TD3, RecurrentPPO, DreamerV3 x zones 0, 3; PPO x 4 zones; main and empty maps
    "paths": (4, 6),  # PPO 0x0 and 3x3 on the Lidar (main map) and the camera (main and empty maps)
}


@pytest.fixture(scope="module")
def paper():
    return load_suite("paper")


@pytest.mark.parametrize("budget", sorted(BUDGETS))
def test_paper_expands_to_every_study_at_every_budget(paper, budget):
    jobs = expand(paper, budget)
    counts = count_by_study(jobs)
    assert {s: (c["train"], c["evaluate"]) for s, c in counts.items()} == PAPER_COUNTS
    trains = [j for j in jobs if j.kind == "train"]
    assert len(trains) == 35 and len(jobs) == 85  # shared runs once: 3 + 16 + 7 + 3 + 6 new per study
    assert len({j.id for j in jobs}) == len(jobs) and len({j.name for j in jobs}) == len(jobs)
    assert {j.config["preset"] for j in trains} == {BUDGETS[budget].preset}
    by_name = {j.name.rsplit("-", 1)[0]: j for j in trains}
    clean, noisy = by_name["ppo-lidar-random-z0"], by_name["ppo-lidar-random-z3"]
    assert clean.studies == ("modality", "lidar_noise", "paths")
    assert clean.config["steps"] == BUDGETS[budget].steps(500_000, "ppo", "lidar")
    assert noisy.config["steps"] == BUDGETS[budget].steps(100_000, "ppo", "lidar")
    if budget == "cpu":  # Lidar runs to their plateau, zone-trained ones too; image runs scaled
        assert clean.config["steps"] == noisy.config["steps"] == 500_000
        assert by_name["td3-lidar-random-z3"].config["steps"] == 100_000
        assert by_name["ppo-camera-static-z3"].config["steps"] == 20_000
    assert noisy.config["env"]["lidar_zone"] == 3.0 and noisy.config["env"]["camera_zone"] == 0.0
    assert by_name["dreamerv3-camera-random-z3"].config["env"]["camera_zone"] == 3.0
    evaluations = [j for j in jobs if j.kind == "evaluate"]
    assert all(j.needs in {t.id for t in trains} for j in evaluations)
    assert {(j.config["spec"]["episodes"], j.config["spec"]["repeats"]) for j in evaluations} == {
        (BUDGETS[budget].episodes, BUDGETS[budget].repeats)
    }
    empty = [j for j in evaluations if j.name.endswith("/empty")]
    assert len(empty) == 15 and all(j.config["spec"]["map"] == "empty" for j in empty)


def test_paper_budget_puts_camera_dreamer_and_td3_jobs_on_a_gpu(paper):
    jobs = [j for j in expand(paper, "paper") if j.kind == "train"]
    on_gpu = {j.name for j in jobs if j.gpus}
    heavy = {
        j.name for j in jobs if j.config["env"]["modality"] == "camera" or j.config["algo"] in ("dreamerv3", "td3")
    }
    assert on_gpu == heavy and len(on_gpu) == 23
    assert all(j.config["params"]["device"] == ("cuda" if j.gpus else "cpu") for j in jobs)
    assert not any(j.gpus for j in expand(paper, "cpu"))


def test_paper_budget_has_the_published_settings(paper):
    jobs = {j.name: j for j in expand(paper, "paper") if j.kind == "train"}
    td3 = jobs["td3-lidar-random-z0-500k"].config
    assert td3["params"]["batch_size"] == 16384 and td3["params"]["net_arch"] == [400, 300]
    assert jobs["ppo-camera-static-z0-500k"].config["env"]["image_size"] == 160
    assert {j.config["params"]["learning_rate"] for n, j in jobs.items() if n.startswith("ppo-lidar-random-z0-lr")} == {
        3e-2,
        3e-3,
        3e-4,
        3e-5,
    }


def test_job_ids_are_content_hashes_stable_across_processes(paper):
    assert job_id("train", {"b": 1, "a": [1, 2]}) == job_id("train", {"a": [1, 2], "b": 1})
    assert job_id("train", {"a": 1}) != job_id("evaluate", {"a": 1}) != job_id("train", {"a": 2})
    assert job_id("train", {"a": 1}) == "56156198aa67a0c8"  # sha256(b'{"config":{"a":1},"kind":"train"}')
    code = (
        "from deniednav.suites.jobs import expand; from deniednav.suites.spec import load_suite; "
        "print(' '.join(j.id for j in expand(load_suite('paper'), 'smoke')))"
    )
    other = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONHASHSEED": "123", "PATH": ""},
    ).stdout.split()
    assert other == [j.id for j in expand(paper, "smoke")]


def test_a_changed_setting_adds_a_run_and_renames_nothing(paper):
    base = {j.name: j.id for j in expand(paper, "smoke")}
    studies = list(paper.studies)  # the modality study's Lidar run now has 3 epochs; lidar_noise and paths keep 2
    grid = studies[0].train[0]
    studies[0] = dataclasses.replace(
        studies[0], train=(dataclasses.replace(grid, params={"n_epochs": 3}), *studies[0].train[1:])
    )
    changed = {j.name: j for j in expand(dataclasses.replace(paper, studies=tuple(studies)), "smoke")}
    new = sorted(set(changed) - set(base))
    assert len(new) == 2 and new[0].startswith("ppo-lidar-random-z0-1k-o") and new[1] == f"{new[0]}/main"
    assert changed[new[0]].config["params"]["n_epochs"] == 3 and changed[new[0]].studies == ("modality",)
    assert set(base) - set(changed) == set()  # every other job keeps its name and its id
    assert all(changed[n].id == i for n, i in base.items())
    assert changed["ppo-lidar-random-z0-1k"].studies == ("lidar_noise", "paths")


def test_two_evaluations_of_one_condition_are_refused(tmp_path):
    path = tmp_path / "suite.yaml"
    path.write_text(
        "name: twice\nevaluations: [{name: a, zones: [0, 3]}, {name: b, zones: [3, 5]}]\n"
        "studies: [{name: s, train: [{algos: [ppo]}]}]\n"
    )
    with pytest.raises(ValueError, match="evaluations 'a' and 'b' both run ppo-lidar-random-z0-1k on zone 3"):
        expand(load_suite_file(path), "smoke")


def test_suite_round_trips_through_plain_data(paper):
    again = Suite.from_dict(json.loads(json.dumps(paper.to_dict())))
    assert [j.id for j in expand(again, "cpu")] == [j.id for j in expand(paper, "cpu")]


@pytest.mark.parametrize(
    "old, new, message",
    [
        ('name = "tiny"', 'name = "tiny"\ncolour = "red"', "unknown key(s) in"),
        ('algos = ["ppo", "td3"]', 'algos = ["sac"]', "unknown algos ['sac']"),
        ("zones = [0, 3]", "zones = [0, 3]\nframes = 4", "unknown evaluation argument(s) ['frames']"),
        ("steps = 300", "steps = -5", "steps must be an integer >= 1"),
        ('algos = ["ppo", "td3"]', 'algos = ["ppo"]\nmodalities = ["sonar"]', "unknown modalities ['sonar']"),
        ("episodes = 4", "episodes = 0", "budgets.tiny: episodes must be an integer >= 1"),
        ('name = "one"', 'name = "one"\npaths = "no"', "paths must be true or false"),
        ("zones = [0, 3]", "zones = [0, 3]\nepisodes = 10", "the budget decides the episodes"),
        ("zones = [0, 3]", 'zones = [0, 3]\n[[evaluations]]\nname = "main"', "more than one evaluation named"),
        ('name = "one"', 'name = "one"\nevaluations = ["mian"]', "asks for evaluations ['mian']"),
    ],
)
def test_suite_file_errors_name_the_problem(tmp_path, old, new, message):
    path = tmp_path / "suite.toml"
    path.write_text(TINY.replace(old, new, 1))
    with pytest.raises(ValueError, match=re.escape(message)):
        load_suite_file(path)


def test_expansion_errors_name_the_study(tmp_path):
    path = tmp_path / "suite.yaml"
    path.write_text("name: big\nevaluations: []\nstudies:\n- name: huge\n  train:\n  - algos: [ppo]\n    zones: [12]\n")
    with pytest.raises(ValueError, match=r"ppo-lidar-random-z12-1k \(studies \['huge'\]\): lidar_zone=12.0 m is not"):
        expand(load_suite_file(path), "smoke")
    path.write_text(
        "name: big\nevaluations: [{name: far, map: nowhere.toml}]\nstudies:\n- name: fine\n  train:\n  - algos: [ppo]\n"
    )
    where = r"evaluation 'far' of ppo-lidar-random-z0-500k \(studies \['fine'\]\): .*nowhere"
    with pytest.raises(ValueError, match=where):
        expand(load_suite_file(path), "paper")


def test_unknown_suite_budget_and_file_kind(tmp_path, paper):
    with pytest.raises(ValueError, match="unknown suite 'papper'"):
        load_suite("papper")
    with pytest.raises(ValueError, match="no budget 'huge'; choose one of"):
        expand(paper, "huge")
    (tmp_path / "s.json").write_text("{}")
    with pytest.raises(ValueError, match=re.escape("must be .toml, .yaml or .yml")):
        load_suite_file(tmp_path / "s.json")
    (tmp_path / "s.toml").write_text("name = [")
    with pytest.raises(ValueError, match="not a valid TOML file"):
        load_suite_file(tmp_path / "s.toml")


def test_a_suite_file_can_add_a_budget(tmp_path):
    path = tmp_path / "suite.toml"
    path.write_text(
        TINY + "[budgets.mini]\npreset = 'smoke'\nstep_scale = 0.5\nmin_steps = 64\nepisodes = 3\n"
        "repeats = 1\ncheckpoints = 1\nevaluations = 0\neval_episodes = 2\n"
    )
    jobs = expand(load_suite_file(path), "mini")
    assert [j.config.get("steps") for j in jobs] == [150] * 4 + [None] * 4
    assert {j.config["spec"]["episodes"] for j in jobs[4:]} == {3}


def test_the_denial_suite_compares_clean_and_curriculum_runs_under_three_new_effects():
    jobs = expand(load_suite("denial"), "smoke")
    trains = {j.name: j for j in jobs if j.kind == "train"}
    assert len(trains) == 4 and len(jobs) == 10
    clean = next(j for j in trains.values() if j.config["curriculum_steps"] == 0)
    assert clean.studies == ("dropout", "spoof", "freeze") and clean.config["env"]["lidar_zone"] == 0.0
    curricula = [j for j in trains.values() if j.config["curriculum_steps"]]
    assert sorted(j.config["env"]["lidar_effect"].split("(")[0] for j in curricula) == ["dropout", "freeze", "spoof"]
    for j in curricula:  # clean for 30 % of the steps, then zones growing to full size by 70 %
        steps = j.config["steps"]
        assert (j.config["curriculum_start"], j.config["curriculum_steps"]) == (round(0.3 * steps), round(0.4 * steps))
        assert "-cur0.4-at0.3-" in j.name
    effects = sorted(j.config["spec"]["lidar_effect"].split("(")[0] for j in jobs if j.kind == "evaluate")
    assert effects == ["dropout", "dropout", "freeze", "freeze", "spoof", "spoof"]


@pytest.mark.parametrize(
    "share, start, message",
    [
        (0.5, 0.6, r"curriculum_start \+ curriculum must be at most 1"),
        (0.0, 0.3, "curriculum_start delays a curriculum: it needs curriculum > 0"),
        (0.5, -0.1, r"curriculum_start must be a share of the steps in \[0, 1\], got -0.1"),
    ],
)
def test_a_delayed_curriculum_is_checked(share, start, message):
    with pytest.raises(ValueError, match=message):
        TrainGrid(algos=("ppo",), zones=(3.0,), curriculum=share, curriculum_start=start)


GNSS_SUITE = """
name = "gnss"
[[evaluations]]
name = "gnss"
zones = [0, 5]
denied = "goal"
goal_effect = "goal_noise(distance_std=2, angle_std=1)"
modalities = ["lidar"]
[[studies]]
name = "gnss"
[[studies.train]]
algos = ["ppo"]
"""


def test_a_suite_evaluation_can_deny_the_goal_vector(tmp_path):
    path = tmp_path / "gnss.toml"
    path.write_text(GNSS_SUITE)
    suite = load_suite_file(path)
    spec = suite.evaluations[0].spec
    assert (spec.denied, spec.goal_effect) == ("goal", "goal_noise(distance_std=2, angle_std=1)")
    assert Suite.from_dict(suite.to_dict()) == suite
    (job,) = [j for j in expand(suite, "smoke") if j.kind == "evaluate"]
    assert job.config["spec"]["denied"] == "goal" and job.config["spec"]["goal_effect"] == spec.goal_effect
    path.write_text(GNSS_SUITE.replace("goal_noise(distance_std=2, angle_std=1)", "fog"))
    with pytest.raises(ValueError, match=re.escape("evaluations[0]: goal_effect='fog' is not allowed")):
        load_suite_file(path)
    camera = GNSS_SUITE.replace('modalities = ["lidar"]\n', "").replace(
        'algos = ["ppo"]', 'algos = ["ppo"]\nmodalities = ["camera"]'
    )
    path.write_text(camera)  # every modality gets the evaluation: a camera policy has no goal vector to deny
    with pytest.raises(ValueError, match=r"evaluation 'gnss' of ppo-camera.*camera modality's observations"):
        expand(load_suite_file(path), "smoke")


def test_the_main_suite_trains_ppo_clean_and_on_3_m_zones_on_three_seeds():
    jobs = expand(load_suite("main"), "learn")
    trains = [j for j in jobs if j.kind == "train"]
    assert len(trains) == 6 and len(jobs) == 12
    assert sorted((j.config["env"]["lidar_zone"], j.config["seed"]) for j in trains) == [
        (z, s) for z in (0.0, 3.0) for s in (0, 1, 2)
    ]
    assert {j.config["steps"] for j in trains} == {500_000} and {j.config["preset"] for j in trains} == {"cpu"}
    assert {j.config["env"]["dt"] for j in trains} == {0.4}  # the reference profile
    evaluations = [j for j in jobs if j.kind == "evaluate"]
    assert {
        (tuple(j.config["spec"]["zones"]), j.config["spec"]["episodes"], j.config["spec"]["repeats"])
        for j in evaluations
    } == {((0.0, 3.0, 5.0, 7.0), 100, 5)}


def test_a_budget_can_give_lidar_runs_their_own_steps(tmp_path):
    path = tmp_path / "suite.toml"
    path.write_text(
        TINY + "[budgets.mini]\npreset = 'smoke'\nstep_scale = 0.5\nmin_steps = 64\nepisodes = 3\n"
        "repeats = 1\ncheckpoints = 1\nevaluations = 0\neval_episodes = 2\n"
        "lidar_steps = {ppo = 320}\n"
    )
    jobs = expand(load_suite_file(path), "mini")
    assert [(j.config.get("algo"), j.config.get("steps")) for j in jobs] == [("ppo", 320)] * 2 + [("td3", 150)] * 2 + [
        (None, None)
    ] * 4
    path.write_text(
        TINY + "[budgets.mini]\npreset = 'smoke'\nstep_scale = 0.5\nmin_steps = 64\nepisodes = 3\n"
        "repeats = 1\ncheckpoints = 1\nevaluations = 0\neval_episodes = 2\n"
        "lidar_steps = {sac = 320}\n"
    )
    with pytest.raises(ValueError, match=r"budgets.mini: unknown lidar_steps \['sac'\]; allowed:"):
        load_suite_file(path)
