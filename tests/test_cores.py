"""The thread default: a job's PyTorch threads are the cores it may use that other work leaves free, never more
than those unless asked for, and an oversubscribing choice is warned about."""

import os
import subprocess
import sys
import warnings

import pytest
import torch

import deniednav.cores as cores
from deniednav.cores import Cores, OversubscribedWarning, default_threads, oversubscription, set_torch_threads


def test_default_threads_share_the_free_cores():
    assert default_threads(cores=Cores(usable=8, busy=0)) == 8
    assert default_threads(cores=Cores(usable=8, busy=3)) == 5
    assert default_threads(jobs=2, cores=Cores(usable=8, busy=0)) == 4
    assert default_threads(jobs=3, cores=Cores(usable=8, busy=2)) == 2
    assert default_threads(jobs=16, cores=Cores(usable=8, busy=0)) == 1  # at least one thread
    with pytest.raises(ValueError, match="at least 1"):
        default_threads(jobs=0, cores=Cores(usable=8, busy=0))


def test_busy_cores_come_from_the_load_and_leave_one(monkeypatch):
    monkeypatch.setattr(cores, "usable_cores", lambda: 2)
    monkeypatch.setattr(cores.os, "getloadavg", lambda: (1.2, 0.0, 0.0))
    assert cores.current_cores() == Cores(usable=2, busy=1)  # the shared case of docs/performance.md
    monkeypatch.setattr(cores.os, "getloadavg", lambda: (9.0, 0.0, 0.0))
    assert cores.current_cores() == Cores(usable=2, busy=1)  # never all of them
    monkeypatch.setattr(cores.os, "getloadavg", lambda: (0.3, 0.0, 0.0))
    assert cores.current_cores().free == 2


def test_cgroup_quota_caps_the_usable_cores(monkeypatch, tmp_path):
    quota = tmp_path / "cpu.max"
    monkeypatch.setattr(cores, "CGROUP_CPU_MAX", quota)
    monkeypatch.setattr(cores.os, "sched_getaffinity", lambda pid: set(range(16)), raising=False)
    quota.write_text("250000 100000\n")  # docker --cpus=2.5
    assert cores.usable_cores() == 3
    quota.write_text("max 100000\n")
    assert cores.usable_cores() == 16
    quota.unlink()
    assert cores.usable_cores() == 16


def test_oversubscription_is_named():
    assert oversubscription(2, cores=Cores(usable=2, busy=0)) is None
    text = oversubscription(2, cores=Cores(usable=2, busy=1))
    assert text is not None and "2 PyTorch threads on 1 free of 2 usable cores (1 kept busy" in text
    assert "--threads" in text
    text = oversubscription(2, jobs=4, cores=Cores(usable=4, busy=0), remedy="run fewer jobs at once (--workers)")
    assert text is not None and "x 4 jobs side by side" in text and text.endswith("(--workers)")


def test_set_torch_threads(monkeypatch):
    before = torch.get_num_threads()
    monkeypatch.setattr(cores, "current_cores", lambda: Cores(usable=4, busy=1))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert set_torch_threads() == 3 and torch.get_num_threads() == 3
            assert set_torch_threads(jobs=3) == 1 and torch.get_num_threads() == 1
            assert set_torch_threads(2) == 2 and torch.get_num_threads() == 2  # an explicit choice that fits
        with pytest.warns(OversubscribedWarning, match="4 PyTorch threads on 3 free"):
            assert set_torch_threads(4) == 4  # --threads still overrides
        assert torch.get_num_threads() == 4
    finally:
        torch.set_num_threads(before)


def test_the_cli_flag_defaults_to_the_free_cores(monkeypatch):
    from deniednav.cli.options import set_threads

    before = torch.get_num_threads()
    monkeypatch.setattr(cores, "current_cores", lambda: Cores(usable=2, busy=1))
    try:
        set_threads(None)
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)


def test_a_local_suite_warns_when_its_jobs_oversubscribe(monkeypatch, tmp_path):
    from deniednav.suites.executors import make_executor
    from deniednav.suites.jobs import Job

    monkeypatch.setattr("deniednav.suites.executors.usable_cores", lambda: 2)
    jobs = [Job(id=f"{k:064x}", kind="train", name=f"job{k}", studies=("main",), config={}) for k in range(4)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        make_executor("local", str(tmp_path), jobs).close()  # two workers of one thread: fits
    with pytest.warns(OversubscribedWarning, match=r"1 PyTorch threads x 4 jobs side by side on 2 free"):
        make_executor("local", str(tmp_path), jobs, workers=4).close()


@pytest.mark.parametrize(("given", "expected"), [(None, "passive"), ("active", "active")])
def test_import_makes_waiting_openmp_threads_sleep_unless_told_otherwise(given, expected):
    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    if given is not None:
        env["OMP_WAIT_POLICY"] = given
    code = "import os, deniednav; print(os.environ['OMP_WAIT_POLICY'])"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == expected
