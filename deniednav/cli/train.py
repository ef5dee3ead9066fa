"""``deniednav train``: train one algorithm on one task into a run directory, or resume one."""

from __future__ import annotations

import argparse
import dataclasses
import textwrap
from typing import Any, cast

from deniednav.cli.flags import add_dataclass_arguments, given_fields, parse_assignments
from deniednav.cli.options import SEED, add_threads, add_trust_flag, integer_in, set_threads
from deniednav.envs.config import MAX_NUM_ENVS, EnvConfig
from deniednav.validation import MAX_SEED, check_writable

TRAIN_RUN_FLAGS = (
    "algo",
    "config",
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

DEVICE_WORDS = "auto (a CUDA GPU when there is one, else the CPU), cpu, cuda, or cuda:N for GPU number N"
"""The devices ``--device`` takes, in words."""


def _train_command(ns: argparse.Namespace) -> None:
    from deniednav.training.train import train

    if ns.resume and ns.config:
        raise ValueError(
            "--config and --resume do not go together: --resume continues a run as its own config.yaml says, "
            "--config FILE starts a new run from FILE"
        )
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
        track=ns.track,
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
    """The config of a new run: the preset's (or the ``--config`` file's), overridden by the flags given."""
    from deniednav.training.config import load_train_config, make_train_config

    env = given_fields(EnvConfig, ns)
    params = parse_assignments(ns.hp or [])
    for flag, key in (("lr", "learning_rate"), ("n_envs", "n_envs"), ("device", "device")):
        if getattr(ns, flag) is not None:
            params[key] = getattr(ns, flag)
    if ns.sheeprl:
        params["sheeprl"] = tuple(ns.sheeprl)
    run_fields = {f: getattr(ns, f) for f in RUN_FIELDS if getattr(ns, f) is not None}
    if ns.config:
        return load_train_config(
            ns.config,
            algo=ns.algo,
            preset=ns.preset,
            steps=ns.steps,
            seed=ns.seed,
            env=env,
            params=params,
            **run_fields,
        )
    if ns.algo is None:
        raise ValueError("--algo is required (or --config FILE, or --resume RUN_DIR)")
    return make_train_config(
        ns.algo,
        env.pop("modality", "lidar"),
        steps=ns.steps,  # None: the preset's length
        preset="cpu" if ns.preset is None else ns.preset,
        seed=0 if ns.seed is None else ns.seed,
        env=env,
        params=params,
        **run_fields,
    )


def device_name(text: str) -> str:
    """An argparse ``type``: a PyTorch device deniednav takes, else argparse's error naming the flag."""
    if text in ("auto", "cpu", "cuda") or (text.startswith("cuda:") and text[5:].isdigit()):
        return text
    raise argparse.ArgumentTypeError(f"must be {DEVICE_WORDS}; got {text!r}")


def add_train_parser(sub: Any) -> None:
    from deniednav.agents.params import ALGORITHMS
    from deniednav.training.config import MAX_EVAL_EPISODES, MAX_STEPS, TrainConfig
    from deniednav.training.presets import PAPER_STEPS, PRESET_NOTES, PRESETS, SMOKE_STEPS

    default = {f.name: f.default for f in dataclasses.fields(TrainConfig)}
    p = sub.add_parser(
        "train",
        help="train TD3, PPO, RecurrentPPO or DreamerV3 into a run directory (or resume one)",
        description=textwrap.fill(
            "Train one algorithm on one task into a run directory. The hyper-parameters come from --preset (or "
            "from a saved config, --config), overridden by --lr and --hp; every environment setting is a flag. "
            "Continue an interrupted run with --resume.",
            width=79,
        ),
        epilog="examples:\n"
        "  deniednav train --algo ppo --modality lidar --lidar-zone 3 --out runs/ppo-l3\n"
        "  deniednav train --algo ppo --preset smoke                    # 512 steps: checks the pipeline\n"
        "  deniednav train --algo ppo --hp use_sde=true --hp sde_sample_freq=4\n"
        "  deniednav train --config runs/ppo-l3/config.yaml --seed 1 --out runs/ppo-l3-seed1\n"
        "  deniednav train --resume runs/ppo-l3",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    training = p.add_argument_group("training", "what to train, and for how long")
    training.add_argument(
        "--algo", choices=sorted(ALGORITHMS), help="the algorithm (required unless --config or --resume)"
    )
    presets = " ".join(f"{k}: {v}." for k, v in PRESET_NOTES.items())
    training.add_argument("--preset", choices=sorted(PRESETS), help=f"{presets} Default: cpu.")
    training.add_argument(
        "--steps",
        type=integer_in(1, MAX_STEPS),
        metavar="N",
        help=f"environment steps to train for, summed over the environments (default: the preset's length: smoke "
        f"{SMOKE_STEPS}, paper {PAPER_STEPS}, cpu by algorithm, see --preset; with --config, the file's)",
    )
    training.add_argument(
        "--seed",
        type=SEED,
        metavar="N",
        help=f"seed of the environments, the networks and the exploration, 0 to {MAX_SEED} (default: 0)",
    )
    training.add_argument(
        "--config",
        metavar="FILE",
        help="start from a saved config.yaml (a run's, or one you wrote) instead of a preset; every other flag "
        "given overrides the file's value (docs/training.md)",
    )
    training.add_argument("--lr", type=float, metavar="RATE", help="learning rate, overriding the preset's")
    training.add_argument(
        "--hp",
        action="append",
        metavar="KEY=VALUE",
        help="set a hyper-parameter, repeatable; the value is YAML: a field of the preset "
        "(--hp batch_size=64 --hp 'net_arch=[256,256]'), or for td3, ppo and recurrent_ppo any keyword of the "
        "Stable-Baselines3 algorithm or of its policy (--hp use_sde=true --hp target_kl=0.01 "
        "--hp 'policy_kwargs={log_std_init: -1, activation_fn: tanh}')",
    )
    training.add_argument(
        "--sheeprl",
        action="append",
        metavar="KEY=VALUE",
        help="dreamerv3 only: a further sheeprl option, repeatable (--sheeprl algo.world_model.kl_free_nats=0.5 "
        "--sheeprl fabric.precision=bf16-mixed; docs/dreamerv3.md lists the allowed ones)",
    )
    training.add_argument(
        "--num-envs",
        "--n-envs",
        dest="n_envs",
        type=integer_in(1, MAX_NUM_ENVS),
        metavar="N",
        help=f"environments simulated side by side, 1 to {MAX_NUM_ENVS}, overriding the preset's (the name "
        "evaluate and record use; --n-envs, SB3's name, works too)",
    )
    training.add_argument(
        "--device", type=device_name, metavar="DEVICE", help=f"PyTorch device: {DEVICE_WORDS} (default: auto)"
    )
    add_threads(cast(argparse.ArgumentParser, training))  # a group takes add_argument as a parser does
    training.add_argument("--resume", metavar="RUN_DIR", help="continue the run in RUN_DIR from its last checkpoint")
    add_trust_flag(
        cast(argparse.ArgumentParser, training),
        "with --resume: unpickle a checkpoint's replay_buffer.pkl (written by older deniednav)",
    )

    output = p.add_argument_group("output", "where the run is written, and what it writes as it goes")
    output.add_argument(
        "--out", metavar="DIR", help="run directory (default: runs/<algo>-<modality>-<preset>-seed<seed>)"
    )
    output.add_argument(
        "--force", action="store_true", help="delete the run in --out (only the files it wrote) and start over"
    )
    output.add_argument(
        "--checkpoint-every",
        type=integer_in(1, MAX_STEPS),
        metavar="STEPS",
        help=f"steps between checkpoints (default: {default['checkpoint_every']})",
    )
    output.add_argument(
        "--eval-every",
        type=integer_in(0, MAX_STEPS),
        metavar="STEPS",
        help=f"steps between deterministic evaluations, which keep the best model; 0 = never "
        f"(default: {default['eval_every']})",
    )
    output.add_argument(
        "--eval-episodes",
        type=integer_in(1, MAX_EVAL_EPISODES),
        metavar="N",
        help=f"episodes of each evaluation (default: {default['eval_episodes']})",
    )
    output.add_argument("--no-progress", action="store_true", help="no progress bar")
    output.add_argument(
        "--track",
        metavar="PROJECT",
        help="also log the run to this Weights & Biases project, syncing its TensorBoard curves (needs "
        "pip install deniednav[track]; with WANDB_MODE=offline the W&B files stay in the run directory)",
    )
    add_dataclass_arguments(p, EnvConfig)
    p.set_defaults(func=_train_command)
