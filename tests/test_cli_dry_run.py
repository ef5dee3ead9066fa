"""``deniednav run --dry-run``: every job of the suite listed once, with what the store holds done."""

import re

from deniednav.cli import main
from deniednav.suites.jobs import expand
from deniednav.suites.spec import load_suite


def test_the_main_suite_lists_every_job_once(tmp_path, capsys):
    jobs = expand(load_suite("main"), "smoke")
    assert main(["run", "main", "--budget", "smoke", "--dry-run", "--store", str(tmp_path / "none")]) == 0
    out = capsys.readouterr().out
    listed = re.findall(r"^ +([0-9a-f]{8})  ", out, flags=re.MULTILINE)
    assert sorted(listed) == sorted(j.id[:8] for j in jobs)  # each once
    trains = [j for j in jobs if j.kind == "train"]
    for job in trains:
        row = next(line for line in out.splitlines() if line.strip().startswith(job.id[:8]))
        seed, steps = str(job.config["seed"]), f"{job.config['steps']:,}"
        assert {"ppo", "lidar", seed, steps, job.name} <= set(row.split()), row
    assert "zone 3 m" in out and "clean" in out and "evaluate main: zones 0 3 5 7 m" in out
    assert f"main at smoke: {len(jobs)} jobs ({len(trains)} training" in out
    assert "done" not in out.replace("done in the store", "")  # no store: no state column


def test_an_existing_store_says_what_is_left_to_run(tmp_path, capsys):
    store = tmp_path / "store"
    store.mkdir()
    assert main(["run", "main", "--budget", "smoke", "--dry-run", "--store", str(store)]) == 0
    out = capsys.readouterr().out
    jobs = len(expand(load_suite("main"), "smoke"))
    assert out.count("to run") == jobs and ", 0 of them done in the store," in out
    assert list(store.iterdir()) == []  # a dry run writes nothing
