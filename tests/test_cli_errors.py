"""The command line's errors: one line naming what failed and what is allowed, never a traceback, and found before
any work starts (issue 16)."""

import errno
import os

import pytest

from deniednav.cli import main
from deniednav.envs.config import EnvConfig
from deniednav.evaluation.spec import EvalSpec
from deniednav.validation import NotWritableError, check_writable

from .evaluation.policies import TurnToGoal

TINY = EvalSpec(zones=(0.0,), episodes=1, repeats=1)
RENDER = ["render", "--map", "empty", "--modality", "lidar"]


def error_line(capsys):
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("\n") == 1, err
    return err.strip()


# ------------------------------------------------------------------------------------------- OS errors


def test_disk_full_is_one_line_naming_the_path(tmp_path, capsys, monkeypatch):
    out = tmp_path / "r.png"

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(out))

    monkeypatch.setattr("deniednav.viz.topdown.render_overview", full)
    assert main([*RENDER, "--out", str(out)]) == 2
    assert error_line(capsys) == (
        f"deniednav render: error: could not write ({out}): {os.strerror(errno.ENOSPC)}; "
        "free some space and run the command again"
    )


def test_permission_error_names_both_paths_of_a_rename(tmp_path, capsys, monkeypatch):
    def denied(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied", "/a/x.tmp", None, "/a/x")

    monkeypatch.setattr("deniednav.viz.topdown.render_overview", denied)
    assert main([*RENDER, "--out", str(tmp_path / "r.png")]) == 2
    assert error_line(capsys) == "deniednav render: error: could not access (/a/x.tmp -> /a/x): Permission denied"


def test_an_output_that_is_a_directory_is_one_line(tmp_path, capsys):
    (tmp_path / "r.png").mkdir()
    assert main([*RENDER, "--out", str(tmp_path / "r.png")]) == 2
    assert error_line(capsys) == f"deniednav render: error: could not access ({tmp_path / 'r.png'}): Is a directory"


def test_an_output_below_a_file_is_refused_before_the_work(tmp_path, capsys, monkeypatch):
    (tmp_path / "file").write_text("x")
    monkeypatch.setattr("deniednav.viz.topdown.render_overview", lambda *a, **k: pytest.fail("rendered"))
    assert main([*RENDER, "--out", str(tmp_path / "file" / "r.png")]) == 2
    file = tmp_path / "file"
    assert error_line(capsys) == (
        f"deniednav render: error: --out {file / 'r.png'}: {file} is a file, not a directory; pick another --out"
    )


def test_train_into_an_unwritable_out_is_refused_before_training(tmp_path, capsys, monkeypatch):
    (tmp_path / "file").write_text("x")
    monkeypatch.setattr("deniednav.training.train.train", lambda *a, **k: pytest.fail("trained"))
    assert main(["train", "--algo", "td3", "--out", str(tmp_path / "file" / "run")]) == 2
    assert error_line(capsys).startswith(f"deniednav train: error: --out {tmp_path / 'file' / 'run'}: ")


def test_evaluate_into_an_unwritable_parent_is_refused_before_any_episode(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    policy = TurnToGoal()
    from deniednav.training.evaluate import evaluate

    with pytest.raises(NotWritableError, match=r"--out .*file.* is a file, not a directory"):
        evaluate(policy, TINY, tmp_path / "file" / "res", env=EnvConfig(map="empty"), progress=False)
    assert policy.calls == 0  # nothing ran, nothing was lost
    assert main(["evaluate", str(tmp_path / "no-run"), "--out", str(tmp_path / "file" / "a" / "b")]) == 2
    assert "--out" in error_line(capsys)


def test_a_directory_without_write_permission_is_refused(tmp_path, monkeypatch):
    # root ignores file modes, so the permission answer is simulated; the probe file is real
    monkeypatch.setattr("deniednav.validation.os.access", lambda path, mode: False)
    with pytest.raises(NotWritableError, match=r"--out .* is not writable \(permission denied\)"):
        check_writable(tmp_path / "new" / "deeper", "--out")


def test_a_read_only_file_system_is_found_by_the_probe_file(tmp_path, monkeypatch, capsys):
    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr("deniednav.validation.tempfile.mkstemp", read_only)
    assert main(["evaluate", str(tmp_path / "no-run"), "--out", str(tmp_path / "res")]) == 2
    assert f"cannot create a file in {tmp_path} ({os.strerror(errno.EROFS)})" in error_line(capsys)


def test_the_probe_leaves_nothing_behind(tmp_path):
    check_writable(tmp_path / "a" / "b", "--out")
    assert list(tmp_path.iterdir()) == []


def test_a_map_without_room_for_the_goal_distance_is_one_line(tmp_path, capsys):
    room = tmp_path / "closet.toml"
    room.write_text('name = "closet"\nspawn_bounds = [-1.0, 1.0, -1.0, 1.0]\n')
    assert main(["render", "--map", str(room), "--out", str(tmp_path / "r.png")]) == 2
    line = error_line(capsys)
    assert line.startswith(
        "deniednav render: error: map 'closet': no free spawn and goal points at least goal_min_distance=4 m apart"
    )


# ------------------------------------------------------------------------------------------------ Ctrl-C


def interrupt(*args, **kwargs):
    raise KeyboardInterrupt


def test_ctrl_c_on_train_says_how_to_resume(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("deniednav.training.train.train", interrupt)
    run = tmp_path / "run"
    assert main(["train", "--algo", "td3", "--out", str(run), "--steps", "100"]) == 130
    assert error_line(capsys) == (
        f"deniednav train: interrupted; {run} keeps its last checkpoint; continue with: deniednav train --resume {run}"
    )


def test_ctrl_c_on_evaluate_says_what_was_kept(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("deniednav.training.evaluate.evaluate", interrupt)
    assert main(["evaluate", str(tmp_path)]) == 130
    assert error_line(capsys).startswith("deniednav evaluate: interrupted; nothing was written")


def test_ctrl_c_on_run_names_the_store(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("deniednav.suites.runner.run_suite", interrupt)
    store = tmp_path / "store"
    assert main(["run", "main", "--store", str(store)]) == 130
    assert error_line(capsys) == (
        f"deniednav run: interrupted; the finished jobs are kept in the store {store}; run the same command to continue"
    )


# ----------------------------------------------------------------------------------------- flag ranges


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["train", "--algo", "td3", "--threads", "-1"], r"argument --threads: must be an integer in \[1, 4096\]"),
        (["evaluate", "RUN", "--threads", "0"], r"argument --threads: must be an integer in \[1, 4096\], got 0"),
        (["train", "--algo", "td3", "--seed", str(2**70)], r"argument --seed: must be an integer in \[0, 4294967295\]"),
        (["render", "--seed", "-1"], r"argument --seed: must be an integer in \[0, 4294967295\]"),
        (["play", "--seed", str(2**32)], r"argument --seed: must be an integer in \[0, 4294967295\]"),
        (["evaluate", "RUN", "--num-envs", "0"], r"argument --num-envs: must be an integer in \[1, 10000\], got 0"),
        (
            ["train", "--algo", "td3", "--n-envs", "0"],
            r"argument --num-envs/--n-envs: must be an integer in \[1, 10000\]",
        ),
        (["record", "RUN", "--episodes", "0"], r"argument --episodes: must be an integer in \[1, 1000\]"),
        (["train", "--algo", "td3", "--steps", "x"], r"argument --steps: must be an integer in \[1, "),
    ],
)
def test_out_of_range_flags_are_refused_by_argparse(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert __import__("re").search(message, err), err
    assert list(tmp_path.iterdir()) == []  # nothing was written


def test_an_evaluation_seed_beyond_numpy_s_range_is_refused(tmp_path, capsys):
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, 4294967295\], got 1180591620717411303424"):
        EvalSpec(seed=2**70)
    assert main(["evaluate", str(tmp_path), "--seed", str(2**70)]) == 2
    assert "seed must be an integer in [0, 4294967295]" in error_line(capsys)


# ---------------------------------------------------------------------------------------- num_envs, device


def test_evaluate_refuses_num_envs_below_one_before_any_episode(tmp_path):
    from deniednav.training.evaluate import evaluate

    policy = TurnToGoal()
    with pytest.raises(ValueError, match=r"num_envs must be an integer in \[1, 10000\], got 0"):
        evaluate(policy, TINY, tmp_path / "res", env=EnvConfig(map="empty"), num_envs=0, progress=False)
    assert policy.calls == 0 and not (tmp_path / "res").exists()


def test_evaluate_on_cuda_without_a_gpu_is_refused_as_train_refuses_it(tmp_path, monkeypatch, capsys):
    import torch

    from deniednav.training.evaluate import evaluate, record

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    policy = TurnToGoal()
    with pytest.raises(ValueError, match=r"device='cuda' was asked for, but PyTorch sees no CUDA GPU here"):
        evaluate(policy, TINY, tmp_path / "res", env=EnvConfig(map="empty"), device="cuda", progress=False)
    assert policy.calls == 0
    with pytest.raises(ValueError, match=r"device='tpu' is not allowed"):
        evaluate(policy, TINY, tmp_path / "res", env=EnvConfig(map="empty"), device="tpu", progress=False)
    with pytest.raises(ValueError, match=r"device='cuda:1' was asked for"):
        record(tmp_path / "no-run", tmp_path / "e.gif", device="cuda:1")
    assert main(["evaluate", str(tmp_path / "no-run"), "--device", "cuda"]) == 2
    assert "device='cuda' was asked for" in error_line(capsys)


def test_a_full_disk_without_a_path_names_the_output_and_how_to_go_on(tmp_path, capsys, monkeypatch):
    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))  # a write to an open file names no path

    monkeypatch.setattr("deniednav.training.train.train", full)
    out = tmp_path / "run"
    assert main(["train", "--algo", "ppo", "--steps", "64", "--preset", "smoke", "--out", str(out)]) == 2
    assert error_line(capsys) == (
        f"deniednav train: error: could not write (under {out}): "
        f"{os.strerror(errno.ENOSPC)}; free some space, then: {out} keeps its last "
        f"checkpoint; continue with: deniednav train --resume {out}"
    )


def test_render_wants_a_png_name_and_leaves_no_partial_file(tmp_path, capsys, monkeypatch):
    (tmp_path / "afile").write_text("mine")
    assert main([*RENDER, "--out", str(tmp_path / "afile")]) == 2
    assert "the file name must end in .png" in error_line(capsys)
    assert (tmp_path / "afile").read_text() == "mine" and not (tmp_path / "afile.png").exists()

    def full(data, path):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr("deniednav.viz.topdown.write_bytes_atomic", full)
    assert main([*RENDER, "--out", str(tmp_path / "r.png")]) == 2
    assert "No space left on device" in error_line(capsys) and not (tmp_path / "r.png").exists()


def test_report_into_a_figures_folder_that_is_a_file_is_one_clear_line(tmp_path, capsys):
    (tmp_path / "d_figures").write_text("mine")
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "d.html")]) == 2
    assert error_line(capsys) == (
        f"deniednav report: error: {tmp_path / 'd_figures'} is a file; the report at "
        f"{tmp_path / 'd.html'} keeps its figures in a folder of that name: move the file "
        "away, or choose another --out"
    )
    (tmp_path / "afile").write_text("mine")
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "afile" / "x.html")]) == 2
    assert "is a file, not a directory; pick another --out" in error_line(capsys)
