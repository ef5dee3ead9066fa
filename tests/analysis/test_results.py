"""load_results: finds every results directory, joins them, and fails clearly on missing or broken files."""

from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from deniednav.analysis.results import load_results
from deniednav.evaluation.records import steps_of
from deniednav.io import write_atomic

from .fake_records import CAMERA_EMPTY, LIDAR_STUDY, FakePolicy, write_fake_results, write_study


def test_finds_every_results_directory_sorted_and_joins_them(lidar_root):
    results = load_results(lidar_root)
    assert results.sources == tuple(sorted(lidar_root / p.policy_id for p in LIDAR_STUDY))
    assert len(results.episodes) == sum(len(p.zones) * p.repeats * p.episodes for p in LIDAR_STUDY)
    assert len(results.steps) == len(results.episodes) * LIDAR_STUDY[0].steps
    assert list(results.policies["policy_id"]) == sorted(p.policy_id for p in LIDAR_STUDY)
    assert len(results.summary) == sum(len(p.zones) for p in LIDAR_STUDY)
    assert {"algo", "train_lidar_zone", "success_mean", "success_se", "spl_mean"} <= set(results.summary.columns)
    assert set(results.training_logs) == {p.policy_id for p in LIDAR_STUDY}
    assert results.evaluations["td3-lidar-z0"][0]["policy_id"] == "td3-lidar-z0"


def test_summary_matches_the_episodes(lidar_root):
    results = load_results(lidar_root)
    eps = results.episodes
    for row in results.summary.itertuples():
        own = eps[(eps["policy_id"] == row.policy_id) & (eps["eval_zone"] == row.eval_zone)]
        per_repeat = own.groupby("repeat")["outcome"].apply(lambda o: (o == "SUCCESS").mean())
        assert row.success_mean == pytest.approx(per_repeat.mean())


def test_results_at_the_root_and_nested_deeper_are_found(tmp_path):
    write_fake_results(tmp_path, FakePolicy("top"))
    write_fake_results(tmp_path / "a" / "b", FakePolicy("deep"))
    assert load_results(tmp_path).sources == (tmp_path, tmp_path / "a" / "b")


def test_missing_root_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere"):
        load_results(tmp_path / "nowhere")


def test_root_without_results_says_what_it_looked_for(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match=r"episodes\.parquet"):
        load_results(tmp_path / "empty")


@pytest.mark.parametrize(("content", "message"), [(b"", "is empty"), (b"not parquet at all", "not a readable")])
def test_empty_or_corrupt_records_name_the_file(tmp_path, content, message):
    folder = write_fake_results(tmp_path / "p", FakePolicy("p"))
    (folder / "steps.parquet").write_bytes(content)
    with pytest.raises(ValueError, match=message) as err:
        load_results(tmp_path)
    assert str(folder / "steps.parquet") in str(err.value)


def test_records_without_rows_are_an_error(tmp_path):
    folder = write_fake_results(tmp_path / "p", FakePolicy("p"))
    episodes = pd.read_parquet(folder / "episodes.parquet")
    write_atomic(episodes.iloc[:0], folder / "episodes.parquet")
    with pytest.raises(ValueError, match="holds no records"):
        load_results(tmp_path)


def test_missing_steps_and_evaluation_files_are_named(tmp_path):
    folder = write_fake_results(tmp_path / "p", FakePolicy("p"))
    (folder / "evaluation.yaml").unlink()
    with pytest.raises(FileNotFoundError, match=r"evaluation\.yaml"):
        load_results(tmp_path)
    (folder / "evaluation.yaml").write_text("[unclosed")
    with pytest.raises(ValueError, match=r"evaluation\.yaml"):
        load_results(tmp_path)
    (folder / "evaluation.yaml").write_text("policy_id: p\n")
    (folder / "steps.parquet").unlink()
    with pytest.raises(FileNotFoundError, match=r"steps\.parquet"):
        load_results(tmp_path)


def test_a_broken_training_log_is_named(tmp_path):
    folder = write_fake_results(tmp_path / "p", FakePolicy("p"))
    (folder / "training_episodes.csv").write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match=r"training_episodes\.csv lacks"):
        load_results(tmp_path)


def test_a_training_log_is_optional(tmp_path):
    write_fake_results(tmp_path / "p", FakePolicy("p", training_log=False))
    assert load_results(tmp_path).training_logs == {}


def test_the_same_condition_in_two_directories_names_both(tmp_path):
    write_fake_results(tmp_path / "one", FakePolicy("p", zones=(0.0, 3.0)))
    write_fake_results(tmp_path / "two", FakePolicy("p", zones=(3.0, 5.0)))
    with pytest.raises(ValueError, match="both hold") as err:
        load_results(tmp_path)
    assert str(tmp_path / "one") in str(err.value) and str(tmp_path / "two") in str(err.value)


def test_one_policy_id_for_two_different_policies_is_an_error(tmp_path):
    write_fake_results(tmp_path / "one", FakePolicy("p", zones=(0.0,)))
    write_fake_results(tmp_path / "two", FakePolicy("p", zones=(3.0,), algo="td3"))
    with pytest.raises(ValueError, match="names different policies"):
        load_results(tmp_path)


def test_one_policy_on_two_maps_keeps_its_paths_apart(tmp_path):
    """steps.parquet has no map column: the same policy, zone and episode on two maps is told apart by source."""
    main = replace(CAMERA_EMPTY, eval_map="td3", zone_placement="random")
    write_study(tmp_path, (CAMERA_EMPTY,))
    write_fake_results(tmp_path / "main", main)
    results = load_results(tmp_path)
    assert len(results.summary) == 2 * len(CAMERA_EMPTY.zones)
    on_empty = results.episodes[(results.episodes["eval_map"] == "empty") & (results.episodes["repeat"] == 0)]
    on_empty = on_empty[on_empty["eval_zone"] == 0]
    joined = steps_of(on_empty, results.steps)
    assert len(joined) == len(on_empty) * CAMERA_EMPTY.steps
    assert set(joined["source"]) == {results.sources.index(Path(tmp_path / CAMERA_EMPTY.policy_id))}


def test_hidden_folders_such_as_an_evaluation_being_written_are_skipped(lidar_root, tmp_path):
    import shutil

    from deniednav.analysis.results import find_result_dirs

    root = tmp_path / "root"
    shutil.copytree(lidar_root, root)
    visible = find_result_dirs(root)
    shutil.copytree(visible[0], root / f".{visible[0].name}.tmp123")
    assert find_result_dirs(root) == visible
