"""``deniednav run`` end to end on a tiny suite: skip, resume after SIGKILL, failure isolation, local vs Ray."""

import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time

import pandas as pd
import pytest
import torch

from deniednav.analysis.store_report import write_store_report
from deniednav.cli import main
from deniednav.suites.runner import run_suite
from deniednav.suites.spec import load_suite_file
from deniednav.suites.store import ResultsStore

from ..support.store_records import assert_same_records, store_records
from ..support.tiny import TINY_SUITE as TINY

BROKEN = """
[[studies]]
name = "broken"
[[studies.train]]
algos = ["ppo"]
steps = 300
params = {batch_size = 1}
"""
"""A run that passes every check of the suite but that SB3 refuses when it builds the model (batch_size > 1)."""


def write_suite(tmp_path, text=TINY, name="tiny.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "deniednav.cli", "run", *map(str, args), "--no-progress"],
        capture_output=True,
        text=True,
        timeout=300,
    )


def index(store):
    return ResultsStore(store).read_index()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The tiny suite run once, uninterrupted, by the local executor."""
    tmp = tmp_path_factory.mktemp("reference")
    suite = write_suite(tmp)
    result = run_suite(load_suite_file(suite), "tiny", tmp / "store", workers=2, progress=False)
    assert result.done == result.jobs == 8 and not result.failed
    write_store_report(tmp / "store")
    return suite, tmp / "store"


def test_a_suite_runs_every_job_once_and_writes_its_report(reference):
    suite, store = reference
    jobs = index(store)
    assert len(jobs) == 8 and jobs["job_id"].is_unique
    assert (jobs["state"] == "done").all() and (jobs["attempts"] == 1).all()
    assert sorted(jobs["kind"]) == ["evaluate"] * 4 + ["train"] * 4
    records = store_records(store)
    assert len(records) == 4
    for episodes, steps in records.values():
        assert len(episodes) == 2 * 2 * 4  # zones x repeats x episodes
        assert not episodes.duplicated(["eval_zone", "repeat", "episode"]).any() and len(steps) > 0
    report = (store / "report.md").read_text()
    assert all(f"td3-lidar-random-z{z}-300" in report for z in (0, 3))
    assert "| one |  | 4 / 4 | 4 / 4 | none |" in report  # the studies and their jobs open the report
    assert all((store / p).is_dir() for p in jobs["output"])


def test_report_command_on_a_store(reference, tmp_path):
    assert main(["report", str(reference[1]), "--out", str(tmp_path / "again.html"), "--no-progress"]) == 0
    assert "| one |  | 4 / 4 | 4 / 4 | none |" in (tmp_path / "again.md").read_text()


def test_running_again_skips_what_is_done_and_redoes_what_is_gone(reference, tmp_path):
    suite, store = reference[0], tmp_path / "store"
    shutil.copytree(reference[1], store)
    before = index(store).set_index("name")
    mtimes = {p: p.stat().st_mtime_ns for p in store.rglob("episodes.parquet")}
    result = run_suite(load_suite_file(suite), "tiny", store, progress=False)
    assert (result.skipped, result.done) == (8, 8)
    assert {p: p.stat().st_mtime_ns for p in store.rglob("episodes.parquet")} == mtimes
    gone = store / before.loc["ppo-lidar-random-z3-300/main", "output"] / "episodes.parquet"
    gone.unlink()
    result = run_suite(load_suite_file(suite), "tiny", store, progress=False)
    assert (result.skipped, result.done) == (7, 8) and gone.is_file()
    after = index(store).set_index("name")
    assert after.loc["ppo-lidar-random-z3-300/main", "attempts"] == 2 and len(after) == 8
    shutil.rmtree(store / before.loc["td3-lidar-random-z0-300", "output"])  # a run lost: trained and evaluated again
    result = run_suite(load_suite_file(suite), "tiny", store, progress=False)
    assert (result.skipped, result.done) == (6, 8)
    assert_same_records(reference[1], store)


def test_sigkill_in_the_middle_then_the_same_command_gives_the_uninterrupted_records(reference, tmp_path):
    suite, store = write_suite(tmp_path), tmp_path / "store"
    args = [
        sys.executable,
        "-m",
        "deniednav.cli",
        "run",
        str(suite),
        "--budget",
        "tiny",
        "--store",
        str(store),
        "--workers",
        "2",
        "--no-progress",
    ]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        jobs = index(store) if (store / "jobs.parquet").is_file() else None
        if jobs is not None and (jobs["state"] == "done").sum() >= 2 and (jobs["state"] == "running").any():
            break
        time.sleep(0.05)
    assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    killed = index(store)
    interrupted = killed[killed["state"] == "running"]
    assert len(interrupted) and (killed["state"] != "done").sum() >= 2
    done = run_cli(suite, "--budget", "tiny", "--store", store)  # at once: it waits for the old jobs to exit
    assert done.returncode == 0, done.stderr
    for job_id in interrupted["job_id"]:  # the killed suite's jobs are gone, not writing on beside the new ones
        first = (store / "logs" / f"{job_id}.log").read_text().splitlines()[0]
        with pytest.raises(ProcessLookupError):
            os.kill(int(first.split(" pid ")[1].split(",")[0]), 0)
    interrupted = set(interrupted["name"])
    jobs = index(store).set_index("name")
    assert len(jobs) == 8 and (jobs["state"] == "done").all()
    assert all(jobs.loc[n, "attempts"] == 2 for n in interrupted)
    assert_same_records(reference[1], store)
    for folder in (store / "runs").iterdir():  # training logs were cut back, not appended to
        log = pd.read_csv(folder / "episodes.csv")
        assert log["step"].is_monotonic_increasing and not log.duplicated().any()


def test_a_failing_job_is_recorded_does_not_stop_the_others_and_is_retried_once_per_run(tmp_path, capsys):
    suite = write_suite(tmp_path, TINY + BROKEN)
    args = ["run", str(suite), "--budget", "tiny", "--store", str(tmp_path / "store"), "--no-progress"]
    assert main(args) == 1
    err = capsys.readouterr().err
    assert "failed: ppo-lidar-random-z0-300-o" in err and "batch_size" in err and "run the same command" in err
    first = index(tmp_path / "store").set_index("name")
    assert (first.loc[first["studies"] == "broken", "attempts"] == [1, 0]).all()
    assert main(args) == 1  # the next run retries it, once, and skips the rest
    assert "8 of 10 jobs done (8 were done before)" in capsys.readouterr().out
    jobs = index(tmp_path / "store").set_index("name")
    broken = jobs[jobs["studies"] == "broken"]
    train = broken[broken["kind"] == "train"].iloc[0]
    assert train["state"] == "failed" and train["attempts"] == 2
    assert "Traceback (most recent call last)" in train["error"]
    assert "`batch_size` must be greater than 1" in train["error"]
    evaluation = broken[broken["kind"] == "evaluate"].iloc[0]
    assert evaluation["state"] == "failed" and evaluation["attempts"] == 0 and "not run" in evaluation["error"]
    others = jobs[jobs["studies"] == "one"]
    assert len(others) == 8 and (others["state"] == "done").all()
    report = (tmp_path / "store" / "report.md").read_text()  # written from what is done
    assert "| broken |  | 0 / 1 | 0 / 1 | ppo-lidar-random-z0-300-o" in report


def test_bad_input_is_refused_before_any_job(tmp_path, capsys, reference):
    suite = write_suite(tmp_path)
    other = write_suite(tmp_path, TINY.replace('name = "tiny"', 'name = "other"', 1), "other.toml")
    store = reference[1]
    before = index(store)
    assert main(["run", str(other), "--budget", "tiny", "--store", str(store)]) == 2
    assert "belongs to suite 'tiny' at budget 'tiny', not 'other'" in capsys.readouterr().err
    assert main(["run", str(suite), "--budget", "smoke", "--store", str(store)]) == 2
    assert "not 'tiny' at 'smoke'" in capsys.readouterr().err
    pd.testing.assert_frame_equal(index(store), before)
    fresh = tmp_path / "fresh"
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    assert (
        main(
            [
                "run",
                str(suite),
                "--budget",
                "tiny",
                "--store",
                str(fresh),
                "--executor",
                "ray",
                "--address",
                f"127.0.0.1:{port}",
            ]
        )
        == 2
    )
    assert f"no Ray cluster answers at 127.0.0.1:{port}" in capsys.readouterr().err
    assert not fresh.exists()
    bad = write_suite(tmp_path, TINY.replace('"ppo", "td3"', '"ppo", "sac"'), "bad.toml")
    assert main(["run", str(bad), "--budget", "tiny", "--store", str(fresh)]) == 2
    assert "unknown algos ['sac']" in capsys.readouterr().err
    assert main(["run", str(suite), "--budget", "tiny", "--store", str(fresh), "--workers", "0"]) == 2
    assert "--workers must be an integer >= 1" in capsys.readouterr().err
    if not torch.cuda.is_available():
        assert main(["run", "paper", "--budget", "paper", "--store", str(fresh)]) == 2
        assert "61 jobs run on a CUDA GPU" in capsys.readouterr().err
    assert not fresh.exists()


def test_ray_cluster_gives_the_same_records_as_the_local_executor(tmp_path, reference):
    """A real two-node Ray cluster on 127.0.0.1: a head and a worker, each with one CPU."""
    token = tmp_path / "ray_token"
    token.write_text(secrets.token_hex(16))
    env = {**os.environ, "RAY_AUTH_TOKEN_PATH": str(token), "RAY_USAGE_STATS_ENABLED": "0"}
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    head = [
        "ray",
        "start",
        "--head",
        "--node-ip-address=127.0.0.1",
        f"--port={port}",
        "--num-cpus=1",
        "--num-gpus=0",
        "--include-dashboard=false",
        "--disable-usage-stats",
    ]
    worker = [
        "ray",
        "start",
        f"--address=127.0.0.1:{port}",
        "--node-ip-address=127.0.0.1",
        "--num-cpus=1",
        "--num-gpus=0",
        "--disable-usage-stats",
    ]
    try:
        subprocess.run(head, env=env, check=True, capture_output=True, timeout=120)
        subprocess.run(worker, env=env, check=True, capture_output=True, timeout=120)
        store = tmp_path / "store"
        args = [
            sys.executable,
            "-m",
            "deniednav.cli",
            "run",
            str(reference[0]),
            "--budget",
            "tiny",
            "--store",
            str(store),
            "--executor",
            "ray",
            "--address",
            f"127.0.0.1:{port}",
            "--no-progress",
        ]
        done = subprocess.run(args, env=env, capture_output=True, text=True, timeout=300)
        gpu = subprocess.run(
            [*args[:4], "paper", "--budget", "paper", "--store", str(tmp_path / "gpu"), *args[9:]],
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
    finally:
        subprocess.run(["ray", "stop", "--force"], env=env, capture_output=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "8 of 8 jobs done" in done.stdout
    assert_same_records(reference[1], store)
    assert gpu.returncode == 2 and "61 jobs need a GPU" in gpu.stderr and "has none" in gpu.stderr, gpu.stderr
    assert not (tmp_path / "gpu").exists()
