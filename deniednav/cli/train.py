"""``deniednav train``: train one algorithm on one task into a run directory, or resume one."""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

from deniednav.cli.flags import add_dataclass_arguments, given_fields, parse_assignments
from deniednav.cli.options import SEED, add_threads, add_trust_flag, integer_in, set_threads
from deniednav.envs.config import MAX_NUM_ENVS, EnvConfig
from deniednav.validation import MAX_SEED, check_writable

TRAIN_RUN_FLAGS = (
    "algo",
    "steps",
    "preset",
    "seed",
    "lr",
    "hp",
    "sheeprl",
    "out",
    "checkpoint_every",
    "eval_every",
    "eval_episodes",
    "device",
    "n_envs",
)
"""The flags of a new run, which ``--resume`` refuses (the run continues as its config.yaml says)."""

RUN_FIELDS = ("checkpoint_every", "eval_every", "eval_episodes", "out")
"""Flags that set fields of the run itself, passed to ``make_train_config`` when given."""


def _train_command(ns: argparse.Namespace) -> None:
    from deniednav.training.train import train

    config = _resumed_config(ns) if ns.resume else _new_config(ns)
    check_writable(config.run_dir, "--resume" if ns.resume else "--out")
    resume = f"deniednav train --resume {config.run_dir}"
    ns.interrupted = f"{config.run_dir} keeps its last checkpoint; continue with: {resume}"
    ns.output = str(config.run_dir)
    set_threads(ns.threads)
    path = train(
        config,
        resume=bool(ns.resume),
        force=ns.force,
        progress=not ns.no_progress,
        trusted=ns.trust_model,
    )
    print(f"run directory: {path}")


def _resumed_config(ns: argparse.Namespace) -> Any:
    """The config of the run ``--resume`` names, refusing the flags of a new run."""
    from deniednav.training.config import TrainConfig
    from deniednav.training.run_dir import RunDir

    given = [f for f in TRAIN_RUN_FLAGS if getattr(ns, f) not in (None, [])]
    given += list(given_fields(EnvConfig, ns))
    if given:
        raise ValueError(f"--resume continues the run as configured in its config.yaml; drop {sorted(given)}")
    run = RunDir(ns.resume)
    if not run.is_run():
        raise FileNotFoundError(f"there is no run to resume in {run.path} (no config.yaml)")
    config = TrainConfig.load(run.config)
    return dataclasses.replace(config, out=str(run.path))


def _new_config(ns: argparse.Namespace) -> Any:
    """The config of a new run: the preset's, overridden by the flags given."""
    from deniednav.training.config import make_train_config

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
    run_fields = {f: getattr(ns, f) for f in RUN_FIELDS if getattr(ns, f) is not None}
    return make_train_config(
        ns.algo,
        modality,
        steps=100_000 if ns.steps is None else ns.steps,
        preset="cpu" if ns.preset is None else ns.preset,
        seed=0 if ns.seed is None else ns.seed,
        env=env,
        params=params,
        **run_fields,
    )


def add_train_parser(sub: Any) -> None:
    from deniednav.agents.params import ALGORITHMS
    from deniednav.training.config import TrainConfig
    from deniednav.training.presets import PRESET_NOTES

    default = {f.name: f.default for f in dataclasses.fields(TrainConfig)}

    p = sub.add_parser(
        "train",
        help="train TD3, PPO, RecurrentPPO or DreamerV3 into a run directory (or resume one)",
        description="Train one algorithm on one task. Every environment argument is a flag; "
        "hyper-parameters come from --preset, overridden by --lr and --hp.",
    )
    p.add_argument("--algo", choices=sorted(ALGORITHMS), help="the algorithm (required unless --resume)")
    p.add_argument("--steps", type=integer_in(1, 10**12), help="environment steps to train for (default: 100000)")
    p.add_argument("--preset", help="; ".join(f"{k}: {v}" for k, v in PRESET_NOTES.items()) + " (default: cpu)")
    p.add_argument(
        "--seed",
        type=SEED,
        help=f"seed of environments, networks and exploration, 0 to {MAX_SEED} (default: 0)",
    )
    p.add_argument("--lr", type=float, help="learning rate, overriding the preset's (the learning-rate study)")
    p.add_argument(
        "--n-envs",
        type=integer_in(1, MAX_NUM_ENVS),
        help=f"environments side by side, 1 to {MAX_NUM_ENVS}, overriding the preset's",
    )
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
    p.add_argument(
        "--force",
        action="store_true",
        help="delete the run in --out (only what its manifest.json lists) and start over",
    )
    add_trust_flag(p, "with --resume: unpickle a checkpoint's replay_buffer.pkl (written by older deniednav)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_threads(p)
    add_dataclass_arguments(p, EnvConfig)
    p.set_defaults(func=_train_command)
