"""Results carry their identity: ids hash what differs from the defaults, every job directory holds its job's id,
an edited evaluation, budget or map file runs again, and older or damaged stores are taken over, never mixed."""

import shutil
from pathlib import Path

import pandas as pd
import pytest

from deniednav.analysis.report import write_report
from deniednav.analysis.store_report import write_store_report
from deniednav.cli import main
from deniednav.denial.shapes import Zone
from deniednav.suites import identity
from deniednav.suites.identity import eval_identity, job_id, stored_id, train_identity
from deniednav.suites.jobs import expand
from deniednav.suites.runner import run_suite
from deniednav.suites.spec import load_suite_file
from deniednav.suites.store import ResultsStore, StoreError
from deniednav.suites.worker import is_complete

from ..support.store_records import store_records
from ..support.tiny import tiny_config

DATA = Path(__file__).parent / "data"
OLD_STORE = DATA / "store_0af4908"
"""A store written by the base commit 0af4908 (``deniednav run data/suite_0af4908.toml --budget tiny``), less its
report, TensorBoard logs and locks: one PPO run and its evaluation on zones 0 and 3."""
OLD_SUITE = (DATA / "suite_0af4908.toml").read_text()

ROOM = """
name = "room"
spawn_bounds = [-5.0, 5.0, -5.0, 5.0]
keep_in = [-4.5, 4.5, -4.5, 4.5]
clearance = 0.5
[[box]]
name = "pillar"
center = [1.0, 1.0]
yaw_deg = 0.0
size = [0.4, 0.4]
material = "wood"
z = [0.0, 2.0]
"""
"""A map of one pillar in an open room (the suite's folder holds it as maps/room.toml)."""
TINY_ROOM = """
name = "room"
[[evaluations]]
name = "main"
zones = [0]
map = "maps/room.toml"
[[studies]]
name = "room"
[[studies.train]]
algos = ["ppo"]
steps = 300
env = { map = "maps/room.toml" }
params = {n_envs = 4, n_steps = 32, batch_size = 64, n_epochs = 2, net_arch = [16, 16]}

[budgets.tiny]""" + OLD_SUITE.split("[budgets.tiny]")[1]


def run(suite: Path, store: Path):
    return run_suite(load_suite_file(suite), "tiny", store, workers=1, progress=False)


def index(store: Path) -> pd.DataFrame:
    return ResultsStore(store).read_index().set_index("job_id")


def zones_of(store: Path, job) -> list[float]:
    return sorted(pd.read_parquet(store / job.output / "episodes.parquet")["eval_zone"].unique())


# ------------------------------------------------------------------------------------------------ ids


def test_ids_hash_only_what_differs_from_the_defaults(monkeypatch):
    config = tiny_config("ppo", env={"zones": (Zone(sensor="lidar", width=2.0),)}).to_dict()
    first = job_id("train", train_identity(config))
    assert train_identity(config)["env"] == {"image_size": 32, "zones": [{"sensor": "lidar", "width": 2.0}]}
    explicit = {**config, "seed": 0, "params": {**config["params"], "gamma": 0.99}}  # defaults written out
    assert job_id("train", train_identity(explicit)) == first
    original = identity.field_defaults

    def with_new_fields(cls):  # a release adds a field with a default to the env, the params and the zones
        extra = {"EnvConfig": {"new_env_field": 1.5}, "PPOParams": {"new_param": [1, 2]}, "Zone": {"new": None}}
        return {**original(cls), **extra.get(cls.__name__, {})}

    monkeypatch.setattr(identity, "field_defaults", with_new_fields)
    newer = {
        **config,
        "env": {**config["env"], "new_env_field": 1.5, "zones": [{**config["env"]["zones"][0], "new": None}]},
        "params": {**config["params"], "new_param": (1, 2)},
    }
    assert job_id("train", train_identity(newer)) == first
    changed = [("seed", 1), ("steps", 301), ("preset", "paper")]
    changed += [
        ("env", {**newer["env"], k: v})
        for k, v in (
            ("new_env_field", 2.0),
            ("dt", 0.3),
            ("map", "empty"),
            ("image_size", 160),
            ("zones", [{**newer["env"]["zones"][0], "width": 2.5}]),
        )
    ]
    changed += [("params", {**newer["params"], k: v}) for k, v in (("new_param", [1]), ("gamma", 0.9))]
    ids = {job_id("train", train_identity({**newer, key: value})) for key, value in changed}
    assert len(ids) == len(changed) and first not in ids
    spec = {"zones": [0.0, 3.0, 5.0, 7.0], "episodes": 100, "repeats": 5, "seed": 0, "map": None}
    assert eval_identity("t", "p", spec, "final")["spec"] == {}  # every value its default
    other = [
        eval_identity("t", "p", {**spec, **c}, "final")
        for c in ({"zones": [0.0]}, {"episodes": 4}, {"repeats": 2}, {"seed": 1}, {"map": "empty"})
    ]
    assert len({job_id("evaluate", o) for o in other}) == 5


# ------------------------------------------------------------------------------------- stale results


def test_an_edited_evaluation_or_budget_runs_again_and_the_report_shows_its_records(tmp_path):
    suite, store = tmp_path / "suite.toml", tmp_path / "store"
    suite.write_text(OLD_SUITE)
    assert run(suite, store).done == 2
    suite.write_text(OLD_SUITE.replace("zones = [0, 3]", "zones = [0, 5]"))
    result = run(suite, store)
    assert (result.skipped, result.done) == (1, 2)  # the training run is kept, the evaluation runs again
    jobs = {j.kind: j for j in expand(load_suite_file(suite), "tiny")}
    assert zones_of(store, jobs["evaluate"]) == [0.0, 5.0] and stored_id(store / jobs["evaluate"].output)
    write_store_report(store)
    report = (store / "report.md").read_text()
    assert "| trained clean | 5x5 |" in report and "| trained clean | 3x3 |" not in report
    assert len(store_records(store)) == 2  # the earlier definition's records are kept, out of the report
    with pytest.raises(
        ValueError,
        match=r"both hold the condition \(.*eval_zone=0\.0.*`deniednav report .*store` "
        r"reports only the suite's current ones",
    ):
        write_report(store / "results", tmp_path / "elsewhere.html")  # the folder holds both definitions' records
    for old, new in (("\nepisodes = 4", "\nepisodes = 3"), ("repeats = 2", "repeats = 1")):  # the budget's
        suite.write_text(OLD_SUITE.replace("zones = [0, 3]", "zones = [0, 5]").replace(old, new))
        train, evaluation = expand(load_suite_file(suite), "tiny")
        assert is_complete(train, store) and not is_complete(evaluation, store)


def test_a_directory_with_another_jobs_id_is_not_reused(tmp_path):
    suite, store = tmp_path / "suite.toml", tmp_path / "store"
    shutil.copytree(OLD_STORE, store)
    suite.write_text(OLD_SUITE)
    (train, evaluation) = expand(load_suite_file(suite), "tiny")
    assert run(suite, store).skipped == 2
    (store / evaluation.output / "job.json").write_text('{"id": "0123456789abcdef"}')
    result = run(suite, store)
    assert (result.skipped, result.done) == (1, 2) and stored_id(store / evaluation.output) == evaluation.id


def test_an_edited_run_config_or_evaluation_spec_runs_the_job_again(tmp_path):
    suite, store = tmp_path / "suite.toml", tmp_path / "store"
    suite.write_text(OLD_SUITE)
    assert run(suite, store).done == 2
    train, evaluation = expand(load_suite_file(suite), "tiny")
    config = store / train.output / "config.yaml"
    config.write_text(config.read_text().replace("seed: 0", "seed: 7"))
    assert not is_complete(train, store)  # a later evaluation or --resume would rebuild the edited run
    result = run(suite, store)
    assert (result.skipped, result.done, result.failed) == (0, 2, ())  # trained again, from the start
    assert "seed: 0" in config.read_text() and all(is_complete(j, store) for j in (train, evaluation))
    meta = store / evaluation.output / "evaluation.yaml"
    meta.write_text(meta.read_text().replace("episodes: 4", "episodes: 3"))
    assert not is_complete(evaluation, store) and is_complete(train, store)
    result = run(suite, store)
    assert (result.skipped, result.done) == (1, 2) and "episodes: 4" in meta.read_text()


def test_a_map_file_is_found_from_the_suite_file_and_known_by_its_content(tmp_path, monkeypatch):
    folder, store = tmp_path / "suite", tmp_path / "store"
    (folder / "maps").mkdir(parents=True)
    (folder / "maps" / "room.toml").write_text(ROOM)
    (folder / "tiny.toml").write_text(TINY_ROOM)
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    assert run(folder / "tiny.toml", store).done == 2
    jobs = expand(load_suite_file(folder / "tiny.toml"), "tiny")
    train = jobs[0]
    assert train.config["env"]["map"] == str(folder / "maps" / "room.toml")
    assert train.identity["env"]["map"].startswith("sha256:")
    moved = tmp_path / "moved"
    shutil.copytree(folder, moved)  # the same map elsewhere: the same ids
    assert [j.id for j in expand(load_suite_file(moved / "tiny.toml"), "tiny")] == [
        j.id for j in expand(load_suite_file(folder / "tiny.toml"), "tiny")
    ]
    assert all(is_complete(j, store) for j in expand(load_suite_file(moved / "tiny.toml"), "tiny"))  # map path aside
    assert all(is_complete(j, store) for j in expand(load_suite_file(folder / "tiny.toml"), "tiny"))
    (folder / "maps" / "room.toml").write_text(ROOM.replace("[1.0, 1.0]", "[-1.0, 1.0]"))
    edited = expand(load_suite_file(folder / "tiny.toml"), "tiny")  # the run and its evaluation run again
    assert not any(is_complete(j, store) for j in edited) and {j.id for j in edited}.isdisjoint(j.id for j in jobs)


def test_dry_run_builds_every_environment_and_names_the_study_of_an_impossible_map(tmp_path, capsys):
    (tmp_path / "small.toml").write_text(
        'name = "small"\nspawn_bounds = [-1.0, 1.0, -1.0, 1.0]\nkeepout = []\nclearance = 0.0\n'
    )  # it loads: its free space is all of it
    suite = tmp_path / "tiny.toml"  # no spawn and goal 4 m apart fit in a 2 m square
    suite.write_text(
        OLD_SUITE.replace('name = "one"', 'name = "cramped"')
        .replace("[0, 3]", "[0]")
        .replace("steps = 300", f'steps = 300\nenv = {{ map = "{tmp_path / "small.toml"}" }}')
    )
    assert main(["run", str(suite), "--budget", "tiny", "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert "(studies ['cramped'])" in err and "spawn" in err and "Traceback" not in err


# ---------------------------------------------------------------------------------------- old stores


def test_a_store_of_the_base_commit_reuses_exactly_the_unchanged_jobs(tmp_path):
    suite, store = tmp_path / "suite.toml", tmp_path / "store"
    shutil.copytree(OLD_STORE, store)
    before = store_records(store)
    write_store_report(store)  # before it is run again, the old store reads as it is
    assert "| trained clean | 3x3 |" in (store / "report.md").read_text()
    suite.write_text(OLD_SUITE)
    result = run(suite, store)
    assert (result.adopted, result.skipped, result.done) == (2, 2, 2)
    jobs = expand(load_suite_file(suite), "tiny")
    assert all(stored_id(store / j.output) == j.id for j in jobs)
    rows = index(store)
    assert set(rows.index) == {j.id for j in jobs}  # the old ids' rows, whose directories moved, are dropped
    assert (rows["state"] == "done").all() and (rows["attempts"] == 0).all()
    assert sorted(p.name for p in (store / "results").iterdir()) == [Path(jobs[1].output).parent.name]
    (key,) = before
    (after,) = store_records(store).values()
    pd.testing.assert_frame_equal(after[0], before[key][0])  # the same records, moved to the new layout
    assert ResultsStore(store).read_identity()["format"] == identity.FORMAT_VERSION
    suite.write_text(OLD_SUITE.replace("zones = [0, 3]", "zones = [0, 5]"))
    result = run(suite, store)
    assert (result.adopted, result.skipped, result.done) == (0, 1, 2)


def test_a_corrupt_store_file_says_how_to_recover_and_the_store_is_kept(tmp_path):
    suite, store = tmp_path / "suite.toml", tmp_path / "store"
    shutil.copytree(OLD_STORE, store)
    suite.write_text(OLD_SUITE)
    assert run(suite, store).skipped == 2
    (store / "store.yaml").write_text("suite: [unclosed\n")
    with pytest.raises(StoreError, match=r"To recover the store, move it away \(mv .*store\.yaml .*\.broken\)"):
        run(suite, store)
    (store / "store.yaml").rename(store / "store.yaml.broken")
    result = run(suite, store)
    assert (result.skipped, result.done) == (2, 2)
    assert ResultsStore(store).read_identity()["suite"] == "old"
    (store / "store.yaml").unlink()
    (store / "jobs.parquet").write_bytes(b"not parquet")  # an unreadable index is an error
    with pytest.raises(StoreError, match=r"jobs\.parquet is not a readable index"):
        run(suite, store)
    (store / "jobs.parquet").rename(store / "jobs.parquet.broken")  # as the error says: the directories remain
    result = run(suite, store)
    assert (result.skipped, result.done) == (2, 2)  # taken over by its runs/ and results/ job.json; none retrained
    assert (index(store)["state"] == "done").all() and (index(store)["attempts"] == 0).all()


def test_an_old_store_s_own_report_is_replaced_and_other_files_are_kept(tmp_path, capsys):
    suite, store = tmp_path / "suite.toml", tmp_path / "store"
    shutil.copytree(OLD_STORE, store)
    (store / "report.md").write_text("an old deniednav's report, written before report manifests\n")
    (store / "report_figures").mkdir()
    (store / "report_figures" / "success_old_study.png").write_bytes(b"old figure")
    (store / "notes.txt").write_text("mine")
    suite.write_text(OLD_SUITE)
    assert main(["run", str(suite), "--budget", "tiny", "--store", str(store), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "2 finished jobs were taken over" in out and f"report: {store / 'report.html'}" in out
    assert "| trained clean | 3x3 |" in (store / "report.md").read_text()  # the old report replaced
    assert not (store / "report_figures" / "success_old_study.png").exists()  # its own stale figure
    assert (store / "notes.txt").read_text() == "mine"
    (store / "report.md").write_text("edited by hand")  # now the report has a manifest: it is guarded
    assert main(["run", str(suite), "--budget", "tiny", "--store", str(store), "--no-progress"]) == 1
    assert "was edited since deniednav report wrote it" in capsys.readouterr().err
    assert (store / "report.md").read_text() == "edited by hand"


def test_an_old_store_s_report_is_rewritten_by_deniednav_report_before_any_run(tmp_path):
    store = tmp_path / "store"
    shutil.copytree(OLD_STORE, store)
    (store / "report.md").write_text("an old deniednav's report, written before report manifests\n")
    write_store_report(store)  # the store layout reserves report.*: the old one is the report's own
    assert "| trained clean | 3x3 |" in (store / "report.md").read_text()


def test_run_exits_non_zero_when_its_report_cannot_be_written(tmp_path, capsys, monkeypatch):
    import errno
    import os

    suite, store = tmp_path / "suite.toml", tmp_path / "store"
    shutil.copytree(OLD_STORE, store)
    suite.write_text(OLD_SUITE)

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(store / "report.html"))

    monkeypatch.setattr("deniednav.analysis.store_report.write_store_report", full)
    assert main(["run", str(suite), "--budget", "tiny", "--store", str(store), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert f"no report: could not write ({store / 'report.html'}): {os.strerror(errno.ENOSPC)}" in err
    assert f"run `deniednav report {store}` once fixed" in err
