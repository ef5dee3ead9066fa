"""The ``deniednav`` command: one entry point, subcommands that are plain typed functions.

Environment flags are generated from :class:`deniednav.envs.config.EnvConfig`, with each field's docstring as
its help, so the command line and the Python API cannot drift apart.
"""

from __future__ import annotations

import argparse
import dataclasses
import errno
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from deniednav.agents.dreamer.requirement import SheeprlMissing
from deniednav.cli_flags import add_dataclass_arguments, dataclass_from_args, given_fields, parse_assignments
from deniednav.envs.config import MAX_NUM_ENVS, EnvConfig
from deniednav.validation import MAX_SEED, check_writable
from deniednav.viz.play import PlayUnavailable

MAX_THREADS = 4096
"""Most PyTorch CPU threads ``--threads`` takes."""


def integer_in(minimum: int, maximum: int) -> Any:
    """An argparse ``type``: an integer in ``[minimum, maximum]``, else argparse's error naming the flag and the
    range (exit status 2, no traceback)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer in [{minimum}, {maximum}], got {text!r}") from None
        if not minimum <= value <= maximum:
            raise argparse.ArgumentTypeError(f"must be an integer in [{minimum}, {maximum}], got {text}")
        return value

    parse.__name__ = "integer"  # argparse's "invalid integer value" wording, should the type be named
    return parse


SEED = integer_in(0, MAX_SEED)
"""The type of every ``--seed``: what NumPy's global seeding (and so Stable-Baselines3) takes."""


def _set_threads(threads: int | None) -> None:
    """PyTorch's CPU threads, when ``--threads`` was given (imports torch only then)."""
    if threads is not None:
        import torch

        torch.set_num_threads(threads)


# ------------------------------------------------------------------------------------------------- render


def render(config: EnvConfig, out: Path, seed: int = 0, steps: int = 0, env_index: int = 0) -> Path:
    """Write a PNG of the map from above beside the camera image, after ``steps`` steps of a scripted drive."""
    from deniednav.envs.vector_env import DeniedNavVectorEnv
    from deniednav.viz.topdown import render_overview

    check_writable(Path(out).parent, "--out", out)
    if Path(out).is_dir():  # the PNG is written beside it and moved over it: say so before any work
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(out))
    env = DeniedNavVectorEnv(num_envs=env_index + 1, **dataclasses.asdict(config))
    env.reset(seed=seed)
    drive = np.tile([0.6, 0.0], (env.num_envs, 1))
    for _ in range(steps):  # a gentle forward drive, to show the robot away from its spawn
        _, _, terminated, truncated, _ = env.step(drive)
        if terminated[env_index] or truncated[env_index]:
            break
    return render_overview(env, out, i=env_index)


def _render_command(ns: argparse.Namespace) -> None:
    config = dataclass_from_args(EnvConfig, ns)
    path = render(config, Path(ns.out), seed=ns.seed, steps=ns.steps, env_index=ns.env_index)
    print(f"wrote {path}")


def _add_trust_flag(p: argparse.ArgumentParser, what: str) -> None:
    """``--trust-model``: the user trusts whoever wrote the files this command loads (docs/security.md)."""
    from deniednav.trust import TRUST_FLAG

    text = f"{what}; this runs code from the file: only for files you trust (docs/security.md)"
    p.add_argument(TRUST_FLAG, dest="trust_model", action="store_true", help=text)


# -------------------------------------------------------------------------------------------------- train

TRAIN_RUN_FLAGS = ("algo", "steps", "preset", "seed", "lr", "hp", "sheeprl", "out", "checkpoint_every",
                   "eval_every", "eval_episodes", "device", "n_envs")  # fmt: skip


def _train_command(ns: argparse.Namespace) -> None:
    from deniednav.training.config import TrainConfig, make_train_config
    from deniednav.training.run_dir import RunDir
    from deniednav.training.train import train

    if ns.resume:
        given = [f for f in TRAIN_RUN_FLAGS if getattr(ns, f) not in (None, [])]
        given += list(given_fields(EnvConfig, ns))
        if given:
            raise ValueError(f"--resume continues the run as configured in its config.yaml; drop {sorted(given)}")
        run = RunDir(ns.resume)
        if not run.is_run():
            raise FileNotFoundError(f"there is no run to resume in {run.path} (no config.yaml)")
        config = TrainConfig.load(run.config)
        config = dataclasses.replace(config, out=str(run.path))
    else:
        if ns.algo is None:
            raise ValueError("--algo is required (or --resume RUN_DIR)")
        env = given_fields(EnvConfig, ns)
        modality = env.pop("modality", "lidar")
        params = parse_assignments(ns.hp or [])
        for flag, key in (("lr", "learning_rate"), ("n_envs", "n_envs"), ("device", "device")):
            if getattr(ns, flag) is not None:
                params[key] = getattr(ns, flag)
        if ns.sheeprl:
            params["sheeprl"] = tuple(ns.sheeprl)
        run_fields = {f: getattr(ns, f) for f in ("checkpoint_every", "eval_every", "eval_episodes", "out")
                      if getattr(ns, f) is not None}  # fmt: skip
        config = make_train_config(
            ns.algo, modality, steps=100_000 if ns.steps is None else ns.steps,
            preset="cpu" if ns.preset is None else ns.preset, seed=0 if ns.seed is None else ns.seed, env=env,
            params=params, **run_fields,
        )  # fmt: skip
    check_writable(config.run_dir, "--resume" if ns.resume else "--out")
    ns.interrupted = (f"{config.run_dir} keeps its last checkpoint; continue with: deniednav train --resume "
                      f"{config.run_dir}")  # fmt: skip
    ns.output = str(config.run_dir)
    _set_threads(ns.threads)
    path = train(config, resume=bool(ns.resume), force=ns.force, progress=not ns.no_progress,
                 trusted=ns.trust_model)  # fmt: skip
    print(f"run directory: {path}")


def _add_train_parser(sub: Any) -> None:
    from deniednav.agents.params import ALGORITHMS
    from deniednav.training.config import TrainConfig
    from deniednav.training.presets import PRESET_NOTES

    default = {f.name: f.default for f in dataclasses.fields(TrainConfig)}

    p = sub.add_parser("train", help="train TD3, PPO, RecurrentPPO or DreamerV3 into a run directory (or resume one)",
                       description="Train one algorithm on one task. Every environment argument is a flag; "
                                   "hyper-parameters come from --preset, overridden by --lr and --hp.")  # fmt: skip
    p.add_argument("--algo", choices=sorted(ALGORITHMS), help="the algorithm (required unless --resume)")
    p.add_argument("--steps", type=integer_in(1, 10**12), help="environment steps to train for (default: 100000)")
    p.add_argument("--preset", help="; ".join(f"{k}: {v}" for k, v in PRESET_NOTES.items()) + " (default: cpu)")
    p.add_argument("--seed", type=SEED, help=f"seed of environments, networks and exploration, 0 to {MAX_SEED} "
                   "(default: 0)")  # fmt: skip
    p.add_argument("--lr", type=float, help="learning rate, overriding the preset's (the learning-rate study)")
    p.add_argument("--n-envs", type=integer_in(1, MAX_NUM_ENVS),
                   help=f"environments side by side, 1 to {MAX_NUM_ENVS}, overriding the preset's")  # fmt: skip
    p.add_argument("--device", help="PyTorch device: auto, cpu, cuda (default: auto)")
    p.add_argument(
        "--hp",
        action="append",
        metavar="KEY=VALUE",
        help="override a hyper-parameter of the preset: --hp batch_size=64 --hp 'net_arch=[256,256]'",
    )
    p.add_argument(
        "--sheeprl",
        action="append",
        metavar="KEY=VALUE",
        help="dreamerv3 only: a further sheeprl option as a Hydra override, "
        "--sheeprl algo.world_model.kl_free_nats=0.5 --sheeprl fabric.precision=bf16-mixed",
    )
    p.add_argument("--out", help="run directory (default: runs/<algo>-<modality>-<preset>-seed<seed>)")
    p.add_argument(
        "--checkpoint-every", type=int, help=f"steps between checkpoints (default: {default['checkpoint_every']})"
    )
    p.add_argument(
        "--eval-every",
        type=int,
        help=f"steps between deterministic evaluations, 0 = never (default: {default['eval_every']})",
    )
    p.add_argument(
        "--eval-episodes", type=int, help=f"episodes of each evaluation (default: {default['eval_episodes']})"
    )
    p.add_argument("--resume", metavar="RUN_DIR", help="continue the run in RUN_DIR from its last checkpoint")
    p.add_argument("--force", action="store_true",
                   help="delete the run in --out (only what its manifest.json lists) and start over")  # fmt: skip
    _add_trust_flag(p, "with --resume: unpickle a checkpoint's replay_buffer.pkl (written by older deniednav)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_threads(p)
    add_dataclass_arguments(p, EnvConfig)
    p.set_defaults(func=_train_command)


def _add_threads(p: argparse.ArgumentParser) -> None:
    p.add_argument("--threads", type=integer_in(1, MAX_THREADS), default=None,
                   help=f"PyTorch CPU threads, 1 to {MAX_THREADS} (default: PyTorch's choice)")  # fmt: skip


# ----------------------------------------------------------------------------------------------- evaluate

MODEL_HELP = "final, best, or the path of a checkpoint's model.zip (model.ckpt for DreamerV3) (default: final)"


def _evaluate_command(ns: argparse.Namespace) -> None:
    from deniednav.evaluation.spec import EvalSpec
    from deniednav.training.evaluate import evaluate

    spec = dataclass_from_args(EvalSpec, ns)
    ns.interrupted = "nothing was written (an evaluation already in --out is kept as it was); run the command again"
    _set_threads(ns.threads)
    out = evaluate(ns.run_dir, spec, ns.out, model=ns.model, modality=ns.modality, policy_id=ns.policy_id,
                   num_envs=ns.num_envs, device=ns.device, force=ns.force, progress=not ns.no_progress,
                   trusted=ns.trust_model)  # fmt: skip
    import pandas as pd

    summary = pd.read_csv(out / "summary.csv")
    table = summary[["eval_zone", "repeats", "success_mean", "success_se", "collision_mean", "timeout_mean"]]
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print(f"results: {out}")


def _add_evaluate_parser(sub: Any) -> None:
    from deniednav.envs.config import MODALITIES
    from deniednav.evaluation.spec import EvalSpec

    p = sub.add_parser("evaluate", help="evaluate a run's model on fixed seeded episode sets (SPEC 6)",
                       description="Evaluate a trained model with deterministic actions on every zone size x "
                                   "repeats x episodes, and write Parquet records and a summary to --out.")  # fmt: skip
    p.add_argument("run_dir", help="the run directory (written by deniednav train)")
    p.add_argument("--out", help="results directory to write (default: results/<run name>)")
    p.add_argument("--model", default="final", help=MODEL_HELP)
    p.add_argument("--modality", choices=MODALITIES, help="refuse unless the run was trained on this modality")
    p.add_argument("--policy-id", help="the policy's name in the records (default: the run directory's name)")
    p.add_argument(
        "--num-envs",
        type=integer_in(1, MAX_NUM_ENVS),
        default=100,
        help=f"environments run side by side, 1 to {MAX_NUM_ENVS}; the records do not depend on it (default: 100)",
    )
    p.add_argument("--device", default="auto", help="PyTorch device for the model (default: auto)")
    p.add_argument("--force", action="store_true", help="replace an evaluation already in --out")
    _add_trust_flag(p, "let SB3 unpickle the model file instead of rebuilding its pickled entries")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_threads(p)
    add_dataclass_arguments(p, EvalSpec)
    p.set_defaults(func=_evaluate_command)


def _record_command(ns: argparse.Namespace) -> None:
    from deniednav.evaluation.spec import EvalSpec
    from deniednav.training.evaluate import record

    spec = dataclass_from_args(EvalSpec, ns)
    path, frames = record(ns.run_dir, ns.out, episodes=ns.episodes, zone=ns.zone, spec=spec, model=ns.model,
                          device=ns.device, progress=not ns.no_progress, trusted=ns.trust_model)  # fmt: skip
    print(f"wrote {path} ({frames} frames)")


def _add_record_parser(sub: Any) -> None:
    from deniednav.evaluation.spec import EvalSpec

    p = sub.add_parser("record", help="write a GIF of a few evaluation episodes of a run's model",
                       description="Drive the first episodes of the evaluation set and write them as a GIF: "
                                   "the map from above, zones, path, Lidar rays, beside the camera image.")  # fmt: skip
    p.add_argument("run_dir", help="the run directory (written by deniednav train)")
    p.add_argument("--out", default="episodes.gif", help="GIF file to write (default: episodes.gif)")
    p.add_argument("--episodes", type=integer_in(1, 1000), default=3, help="episodes to record, 1 to 1000 (default: 3)")
    p.add_argument("--zone", type=float, default=3.0, help="side of the denial zone [m]; 0 = clean (default: 3)")
    p.add_argument("--model", default="final", help=MODEL_HELP)
    p.add_argument("--device", default="auto", help="PyTorch device for the model (default: auto)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_trust_flag(p, "let SB3 unpickle the model file instead of rebuilding its pickled entries")
    add_dataclass_arguments(p, EvalSpec, skip=("zones", "episodes", "repeats"))
    p.set_defaults(func=_record_command)


# ------------------------------------------------------------------------------------------------- report


def _report_command(ns: argparse.Namespace) -> None:
    from deniednav.analysis.report import write_report
    from deniednav.analysis.store_report import is_store, write_store_report

    if is_store(ns.results_dir):  # a suite's store: its current evaluations, with its studies
        html, md = write_store_report(ns.results_dir, ns.out, window=ns.window, progress=not ns.no_progress)
    else:
        out = Path(ns.out or "report.html")
        html, md = write_report(Path(ns.results_dir), out, window=ns.window, progress=not ns.no_progress)
    print(f"wrote {html} and {md}")


def _add_report_parser(sub: Any) -> None:
    p = sub.add_parser("report", help="one HTML page (and a Markdown twin) of every evaluation under a directory",
                       description="Tables and figures of every results directory under RESULTS_DIR, grouped "
                                   "like the paper's studies, with the configs that produced them.")  # fmt: skip
    p.add_argument("results_dir", help="a results directory, a folder holding several, or a suite's store")
    p.add_argument("--out", help="the HTML page to write (default: report.html, STORE/report.html for a store); the "
                   "Markdown twin and a <name>_figures/ folder of SVG and PNG files go beside it; files of those names "
                   "that no earlier report wrote are refused")  # fmt: skip
    p.add_argument("--window", type=int, default=100,
                   help="training episodes in the rolling mean of the training curves (default: 100)")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_report_command)


# --------------------------------------------------------------------------------------------------- play


def _play_command(ns: argparse.Namespace) -> None:
    from deniednav.viz.play import play

    episodes = play(dataclass_from_args(EnvConfig, ns), seed=ns.seed, speed=ns.speed)
    print(f"drove {episodes} episode(s)")


def _add_play_parser(sub: Any) -> None:
    from deniednav.viz.play import KEYS

    p = sub.add_parser("play", help="drive the robot with the keyboard in a window, seeing what the agent sees",
                       description=f"Drive one robot yourself ({KEYS}). Every environment argument is a flag: "
                                   "drive into any zone and effect. Needs a display, and pygame.")  # fmt: skip
    p.add_argument("--seed", type=SEED, default=0, help=f"seed of the first episode, 0 to {MAX_SEED} (default: 0)")
    p.add_argument("--speed", type=float, default=1.0, help="simulated time per real time (default: 1)")
    add_dataclass_arguments(p, EnvConfig)
    p.set_defaults(func=_play_command)


# ---------------------------------------------------------------------------------------------------- run


def _run_command(ns: argparse.Namespace) -> int:
    from deniednav.suites.jobs import count_by_study, expand
    from deniednav.suites.runner import run_suite
    from deniednav.suites.spec import load_suite

    suite = load_suite(ns.suite)
    store = ns.store or f"stores/{suite.name}-{ns.budget}"
    ns.output = store
    ns.interrupted = f"the finished jobs are kept in the store {store}; run the same command to continue"
    if ns.dry_run:
        jobs = expand(suite, ns.budget)
        counts_of = count_by_study(jobs)
        for study, counts in ((s.name, counts_of[s.name]) for s in suite.studies):
            print(f"{study:>20}: {counts['train']:3d} training jobs, {counts['evaluate']:3d} evaluation jobs")
        trains = [j for j in jobs if j.kind == "train"]
        print(f"{suite.name} at {ns.budget}: {len(jobs)} jobs ({len(trains)} training, {len(jobs) - len(trains)} "
              f"evaluation; shared runs counted once), {sum(j.config['steps'] for j in trains):,} training steps, "
              f"{sum(1 for j in jobs if j.gpus)} jobs on a GPU; store {store}")  # fmt: skip
        return 0
    result = run_suite(suite, ns.budget, store, executor=ns.executor, workers=ns.workers, address=ns.address,
                       progress=not ns.no_progress)  # fmt: skip
    print(f"{result.done} of {result.jobs} jobs done ({result.skipped} were done before); store {store}")
    if result.adopted:
        print(f"{result.adopted} finished jobs were taken over from directories an earlier deniednav wrote "
              "(their identity is unchanged; docs/suites.md)")  # fmt: skip
    for name, error in result.failed:
        print(f"  failed: {name}: {error}", file=sys.stderr)
    if result.failed:
        print(f"tracebacks: {store}/jobs.parquet (column error) and {store}/logs/; run the same command to retry",
              file=sys.stderr)  # fmt: skip
    if not ns.no_report:
        from deniednav.analysis.store_report import write_store_report

        try:
            html, _ = write_store_report(store, progress=not ns.no_progress)
            print(f"report: {html}")
        except FileNotFoundError as exc:
            print(f"no report: {describe_os_error(exc)}", file=sys.stderr)
            if exc.errno is None:  # deniednav's "no finished evaluation yet": nothing to report is no failure
                return 1 if result.failed else 0
            return 1
        except (OSError, ValueError, TypeError, KeyError) as exc:
            error = describe_os_error(exc) if isinstance(exc, OSError) else str(exc)
            print(f"no report: {error}; the jobs are kept: run `deniednav report {store}` once fixed",
                  file=sys.stderr)  # fmt: skip
            return 1
    return 1 if result.failed else 0


def _add_run_parser(sub: Any) -> None:
    from deniednav.suites.budgets import BUDGETS
    from deniednav.suites.executors import EXECUTORS
    from deniednav.suites.spec import shipped_suites

    p = sub.add_parser("run", help="run an experiment suite (train, evaluate, report) into a resumable store",
                       description="Expand a suite into training and evaluation jobs, run those the store does not "
                                   "hold yet, and write the report. Run the same command again to resume.")  # fmt: skip
    p.add_argument("suite", help=f"a shipped suite {shipped_suites()} or a suite file (.toml, .yaml)")
    p.add_argument("--budget", default="smoke", help="; ".join(f"{k}: {v.note}" for k, v in BUDGETS.items())
                   + "; or one of the suite file's own (default: smoke)")  # fmt: skip
    p.add_argument("--store", help="the results store directory (default: stores/<suite>-<budget>)")
    p.add_argument("--executor", choices=EXECUTORS, default="local",
                   help="local: worker processes here; ray: tasks on a Ray cluster (default: local)")  # fmt: skip
    p.add_argument("--address", help="--executor ray: the cluster head's HOST:PORT, or 'auto' on a cluster node")
    p.add_argument("--workers", type=int, help="jobs at once (default: local, one per core; ray, the cluster's CPUs)")
    p.add_argument("--dry-run", action="store_true", help="print the jobs per study and stop")
    p.add_argument("--no-report", action="store_true", help="do not write the report at the end")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_command)


# --------------------------------------------------------------------------------------------------- main


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="deniednav", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("render", help="write a PNG of the world from above beside the camera image")
    p.add_argument("--out", default="render.png", help="PNG file to write (default: render.png)")
    p.add_argument("--seed", type=SEED, default=0, help=f"episode seed: spawn, goal and zones, 0 to {MAX_SEED} "
                   "(default: 0)")  # fmt: skip
    p.add_argument("--steps", type=integer_in(0, 1_000_000), default=0,
                   help="steps of a forward drive before the picture, 0 to 1000000 (default: 0)")  # fmt: skip
    p.add_argument("--env-index", type=integer_in(0, MAX_NUM_ENVS - 1), default=0,
                   help="which environment of a batch seeded --seed to draw (default: 0)")  # fmt: skip
    add_dataclass_arguments(p, EnvConfig)
    p.set_defaults(func=_render_command)
    _add_train_parser(sub)
    _add_evaluate_parser(sub)
    _add_record_parser(sub)
    _add_report_parser(sub)
    _add_run_parser(sub)
    _add_play_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command. Its errors are one line on stderr, never a traceback, and return 2: a refused request (a bad
    value, a missing or existing file) and a failure of the operating system (permission, disk full, not a
    directory: what failed, the path and the system's reason). An interruption (Ctrl-C) says what was kept and
    returns 130."""
    parser = build_parser()
    ns = parser.parse_args(argv)
    try:
        code = ns.func(ns)
    except OSError as exc:  # deniednav's own FileNotFoundError / FileExistsError carry a message and no errno
        error = describe_os_error(exc, _output_of(ns), getattr(ns, "interrupted", ""))
        print(f"deniednav {ns.command}: error: {error}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, SheeprlMissing, PlayUnavailable) as exc:
        print(f"deniednav {ns.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        kept = getattr(ns, "interrupted", "what was written so far is kept")
        print(f"deniednav {ns.command}: interrupted; {kept}", file=sys.stderr)
        return 130
    return code if isinstance(code, int) else 0


_WRITING = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EFBIG}


def describe_os_error(exc: OSError, output: str | None = None, kept: str = "") -> str:
    """``<what failed> (<path>): <strerror>`` for an error of the operating system, the message for deniednav's
    own (which carry no errno). An error that names no path (a write to an open file) names the command's
    ``output`` instead; a full disk says how to go on: ``kept``, what the command keeps (its Ctrl-C line), or
    running it again."""
    if exc.errno is None or exc.strerror is None:
        return str(exc)
    what = "could not write" if exc.errno in _WRITING else "could not access"
    paths = " -> ".join(str(p) for p in (exc.filename, exc.filename2) if p is not None)
    where = f" ({paths})" if paths else f" (under {output})" if output else ""
    full = exc.errno in (errno.ENOSPC, errno.EDQUOT)
    again = f"free some space, then: {kept}" if kept else "free some space and run the command again"
    hint = f"; {again}" if full else ""
    return f"{what}{where}: {exc.strerror}{hint}"


def _output_of(ns: argparse.Namespace) -> str | None:
    """Where the command writes: its run directory, ``--out`` or ``--store`` (None if it writes nothing)."""
    for name in ("output", "out", "store"):
        value = getattr(ns, name, None)
        if value:
            return str(value)
    return None


if __name__ == "__main__":
    sys.exit(main())
