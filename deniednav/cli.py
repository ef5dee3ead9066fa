"""The ``deniednav`` command: one entry point, subcommands that are plain typed functions.

Environment flags are generated from :class:`deniednav.envs.config.EnvConfig`, with each field's docstring as
its help, so the command line and the Python API cannot drift apart.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import itertools
import sys
import types
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from deniednav.agents.dreamer.requirement import SheeprlMissing
from deniednav.envs.config import EnvConfig


def field_docs(cls: type) -> dict[str, str]:
    """The one-line docstring under each field of a dataclass, read from its source."""
    tree = ast.parse(inspect.getsource(cls))
    body = tree.body[0].body  # type: ignore[attr-defined]
    docs: dict[str, str] = {}
    for node, nxt in itertools.pairwise(body):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(nxt, ast.Expr)
            and isinstance(nxt.value, ast.Constant)
            and isinstance(nxt.value.value, str)
        ):
            docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def add_dataclass_arguments(parser: argparse.ArgumentParser, cls: type, skip: Sequence[str] = ()) -> None:
    """One ``--flag`` per dataclass field, typed from its annotation, defaulting to the field's default."""
    docs = field_docs(cls)
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        flag = "--" + f.name.replace("_", "-")
        hint, default = hints[f.name], f.default
        help_text = f"{docs.get(f.name, '')} (default: {default})".replace("%", "%%")
        args = typing.get_args(hint)
        if isinstance(hint, types.UnionType) and type(None) in args and len(args) == 2:
            hint = next(a for a in args if a is not type(None))  # optional: unset means None
            args = typing.get_args(hint)
        if hint is bool:
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, default=None, help=help_text)
        elif typing.get_origin(hint) is tuple or (isinstance(hint, types.UnionType) and any(
                typing.get_origin(a) is tuple for a in args)):  # fmt: skip
            parser.add_argument(flag, nargs="+", type=float if f.name != "image_size" else int, default=None,
                                metavar="N", help=help_text)  # fmt: skip
        elif hint in (int, float, str):
            parser.add_argument(flag, type=hint, default=None, help=help_text)
        else:
            raise TypeError(f"no command-line type for {cls.__name__}.{f.name}: {hint}")


def dataclass_from_args(cls: type, ns: argparse.Namespace, **fixed: Any) -> Any:
    """Build the dataclass from parsed flags; flags left unset keep the field's default."""
    kwargs = {**given_fields(cls, ns), **fixed}
    return cls.from_kwargs(**kwargs) if hasattr(cls, "from_kwargs") else cls(**kwargs)


def given_fields(cls: type, ns: argparse.Namespace) -> dict[str, Any]:
    """The dataclass fields that were given as flags, with list values as the field expects them."""
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        value = getattr(ns, f.name, None)
        if value is None:
            continue
        if isinstance(value, list):
            value = tuple(value) if len(value) > 1 or f.name != "image_size" else value[0]
        kwargs[f.name] = value
    return kwargs


def _set_threads(threads: int | None) -> None:
    """PyTorch's CPU threads, when ``--threads`` was given (imports torch only then)."""
    if threads:
        import torch

        torch.set_num_threads(threads)


# ------------------------------------------------------------------------------------------------- render


def render(config: EnvConfig, out: Path, seed: int = 0, steps: int = 0, env_index: int = 0) -> Path:
    """Write a PNG of the map from above beside the camera image, after ``steps`` steps of a scripted drive."""
    from deniednav.envs.vector_env import DeniedNavVectorEnv
    from deniednav.viz.topdown import render_overview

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


# -------------------------------------------------------------------------------------------------- train

TRAIN_RUN_FLAGS = ("algo", "steps", "preset", "seed", "lr", "hp", "sheeprl", "out", "checkpoint_every",
                   "eval_every", "eval_episodes", "device", "n_envs")  # fmt: skip


def parse_assignments(items: Sequence[str]) -> dict[str, Any]:
    """``["batch_size=64", "net_arch=[256, 256]"]`` -> ``{"batch_size": 64, "net_arch": [256, 256]}`` (YAML values)."""
    import yaml

    values: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--hp takes KEY=VALUE, got {item!r}")
        try:
            values[key.strip().replace("-", "_")] = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ValueError(f"--hp {item!r}: the value is not valid YAML ({exc})") from exc
    return values


def _train_command(ns: argparse.Namespace) -> None:
    from deniednav.experiments.config import TrainConfig, make_train_config
    from deniednav.experiments.run_dir import RunDir
    from deniednav.experiments.train import train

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
    _set_threads(ns.threads)
    path = train(config, resume=bool(ns.resume), force=ns.force, progress=not ns.no_progress)
    print(f"run directory: {path}")


def _add_train_parser(sub: Any) -> None:
    from deniednav.agents.params import ALGORITHMS
    from deniednav.experiments.config import TrainConfig
    from deniednav.experiments.presets import PRESET_NOTES

    default = {f.name: f.default for f in dataclasses.fields(TrainConfig)}

    p = sub.add_parser("train", help="train TD3, PPO, RecurrentPPO or DreamerV3 into a run directory (or resume one)",
                       description="Train one algorithm on one task. Every environment argument is a flag; "
                                   "hyper-parameters come from --preset, overridden by --lr and --hp.")  # fmt: skip
    p.add_argument("--algo", choices=sorted(ALGORITHMS), help="the algorithm (required unless --resume)")
    p.add_argument("--steps", type=int, help="environment steps to train for (default: 100000)")
    p.add_argument("--preset", help="; ".join(f"{k}: {v}" for k, v in PRESET_NOTES.items()) + " (default: cpu)")
    p.add_argument("--seed", type=int, help="seed of environments, networks and exploration (default: 0)")
    p.add_argument("--lr", type=float, help="learning rate, overriding the preset's (the learning-rate study)")
    p.add_argument("--n-envs", type=int, help="environments side by side, overriding the preset's")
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
    p.add_argument("--force", action="store_true", help="delete the run already in --out and start over")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--threads", type=int, default=None, help="PyTorch CPU threads (default: PyTorch's choice)")
    add_dataclass_arguments(p, EnvConfig)
    p.set_defaults(func=_train_command)


# ----------------------------------------------------------------------------------------------- evaluate

MODEL_HELP = "final, best, or the path of a checkpoint's model.zip (model.ckpt for DreamerV3) (default: final)"


def _evaluate_command(ns: argparse.Namespace) -> None:
    from deniednav.evaluation.spec import EvalSpec
    from deniednav.experiments.evaluate import evaluate

    spec = dataclass_from_args(EvalSpec, ns)
    _set_threads(ns.threads)
    out = evaluate(ns.run_dir, spec, ns.out, model=ns.model, modality=ns.modality, policy_id=ns.policy_id,
                   num_envs=ns.num_envs, device=ns.device, force=ns.force, progress=not ns.no_progress)  # fmt: skip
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
        type=int,
        default=100,
        help="environments run side by side; the records do not depend on it (default: 100)",
    )
    p.add_argument("--device", default="auto", help="PyTorch device for the model (default: auto)")
    p.add_argument("--force", action="store_true", help="replace an evaluation already in --out")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--threads", type=int, default=None, help="PyTorch CPU threads (default: PyTorch's choice)")
    add_dataclass_arguments(p, EvalSpec)
    p.set_defaults(func=_evaluate_command)


def _record_command(ns: argparse.Namespace) -> None:
    from deniednav.evaluation.spec import EvalSpec
    from deniednav.experiments.evaluate import record

    spec = dataclass_from_args(EvalSpec, ns)
    path, frames = record(ns.run_dir, ns.out, episodes=ns.episodes, zone=ns.zone, spec=spec, model=ns.model,
                          device=ns.device, progress=not ns.no_progress)  # fmt: skip
    print(f"wrote {path} ({frames} frames)")


def _add_record_parser(sub: Any) -> None:
    from deniednav.evaluation.spec import EvalSpec

    p = sub.add_parser("record", help="write a GIF of a few evaluation episodes of a run's model",
                       description="Drive the first episodes of the evaluation set and write them as a GIF: "
                                   "the map from above, zones, path, Lidar rays, beside the camera image.")  # fmt: skip
    p.add_argument("run_dir", help="the run directory (written by deniednav train)")
    p.add_argument("--out", default="episodes.gif", help="GIF file to write (default: episodes.gif)")
    p.add_argument("--episodes", type=int, default=3, help="episodes to record (default: 3)")
    p.add_argument("--zone", type=float, default=3.0, help="side of the denial zone [m]; 0 = clean (default: 3)")
    p.add_argument("--model", default="final", help=MODEL_HELP)
    p.add_argument("--device", default="auto", help="PyTorch device for the model (default: auto)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_dataclass_arguments(p, EvalSpec, skip=("zones", "episodes", "repeats"))
    p.set_defaults(func=_record_command)


# ------------------------------------------------------------------------------------------------- report


def _report_command(ns: argparse.Namespace) -> None:
    from deniednav.analysis.report import write_report

    html, md = write_report(Path(ns.results_dir), Path(ns.out), window=ns.window, progress=not ns.no_progress)
    print(f"wrote {html} and {md}")


def _add_report_parser(sub: Any) -> None:
    p = sub.add_parser("report", help="one HTML page (and a Markdown twin) of every evaluation under a directory",
                       description="Tables and figures of every results directory under RESULTS_DIR, grouped "
                                   "like the paper's studies, with the configs that produced them.")  # fmt: skip
    p.add_argument("results_dir", help="a results directory, or a folder holding several")
    p.add_argument("--out", default="report.html", help="the HTML page to write (default: report.html); the "
                   "Markdown twin and a <name>_figures/ folder of SVG and PNG files go beside it")  # fmt: skip
    p.add_argument("--window", type=int, default=100,
                   help="training episodes in the rolling mean of the training curves (default: 100)")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_report_command)


# --------------------------------------------------------------------------------------------------- main


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="deniednav", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("render", help="write a PNG of the world from above beside the camera image")
    p.add_argument("--out", default="render.png", help="PNG file to write (default: render.png)")
    p.add_argument("--seed", type=int, default=0, help="episode seed: spawn, goal and zones (default: 0)")
    p.add_argument("--steps", type=int, default=0, help="steps of a forward drive before the picture (default: 0)")
    p.add_argument("--env-index", type=int, default=0,
                   help="which environment of a batch seeded --seed to draw (default: 0)")  # fmt: skip
    add_dataclass_arguments(p, EnvConfig)
    p.set_defaults(func=_render_command)
    _add_train_parser(sub)
    _add_evaluate_parser(sub)
    _add_record_parser(sub)
    _add_report_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    ns = parser.parse_args(argv)
    try:
        ns.func(ns)
    except (ValueError, TypeError, FileNotFoundError, FileExistsError, SheeprlMissing) as exc:
        print(f"deniednav {ns.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130  # what was written is kept; the train command says how to resume
    return 0


if __name__ == "__main__":
    sys.exit(main())
