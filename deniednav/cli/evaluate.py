"""``deniednav evaluate`` and ``deniednav record``: a run's model on the fixed seeded episode sets, as records or a
GIF."""

from __future__ import annotations

import argparse
from typing import Any

from deniednav.cli.flags import add_dataclass_arguments, dataclass_from_args
from deniednav.cli.options import add_threads, add_trust_flag, integer_in, set_threads
from deniednav.envs.config import MAX_NUM_ENVS

MODEL_HELP = "final, best, or the path of a checkpoint's model.zip (model.ckpt for DreamerV3) (default: final)"
TRUST_HELP = "let SB3 unpickle the model file instead of rebuilding its pickled entries"
SUMMARY_COLUMNS = ["eval_zone", "repeats", "success_mean", "success_se", "collision_mean", "timeout_mean"]
"""The columns of summary.csv that ``deniednav evaluate`` prints."""


def _evaluate_command(ns: argparse.Namespace) -> None:
    from deniednav.evaluation.spec import EvalSpec
    from deniednav.training.evaluate import evaluate

    spec = dataclass_from_args(EvalSpec, ns)
    ns.interrupted = "nothing was written (an evaluation already in --out is kept as it was); run the command again"
    set_threads(ns.threads)
    out = evaluate(
        ns.run_dir,
        spec,
        ns.out,
        model=ns.model,
        modality=ns.modality,
        policy_id=ns.policy_id,
        num_envs=ns.num_envs,
        device=ns.device,
        force=ns.force,
        progress=not ns.no_progress,
        trusted=ns.trust_model,
    )
    import pandas as pd

    table = pd.read_csv(out / "summary.csv")[SUMMARY_COLUMNS]
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print(f"results: {out}")


def add_evaluate_parser(sub: Any) -> None:
    from deniednav.envs.config import MODALITIES
    from deniednav.evaluation.spec import EvalSpec

    p = sub.add_parser(
        "evaluate",
        help="evaluate a run's model on fixed seeded episode sets (SPEC 6)",
        description="Evaluate a trained model with deterministic actions on every zone size x "
        "repeats x episodes, and write Parquet records and a summary to --out.",
    )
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
    add_trust_flag(p, TRUST_HELP)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_threads(p)
    add_dataclass_arguments(p, EvalSpec)
    p.set_defaults(func=_evaluate_command)


def _record_command(ns: argparse.Namespace) -> None:
    from deniednav.evaluation.spec import EvalSpec
    from deniednav.training.evaluate import record

    spec = dataclass_from_args(EvalSpec, ns)
    path, frames = record(
        ns.run_dir,
        ns.out,
        episodes=ns.episodes,
        zone=ns.zone,
        spec=spec,
        model=ns.model,
        device=ns.device,
        progress=not ns.no_progress,
        trusted=ns.trust_model,
    )
    print(f"wrote {path} ({frames} frames)")


def add_record_parser(sub: Any) -> None:
    from deniednav.evaluation.spec import EvalSpec

    p = sub.add_parser(
        "record",
        help="write a GIF of a few evaluation episodes of a run's model",
        description="Drive the first episodes of the evaluation set and write them as a GIF: "
        "the map from above, zones, path, Lidar rays, beside the camera image.",
    )
    p.add_argument("run_dir", help="the run directory (written by deniednav train)")
    p.add_argument("--out", default="episodes.gif", help="GIF file to write (default: episodes.gif)")
    p.add_argument("--episodes", type=integer_in(1, 1000), default=3, help="episodes to record, 1 to 1000 (default: 3)")
    p.add_argument("--zone", type=float, default=3.0, help="side of the denial zone [m]; 0 = clean (default: 3)")
    p.add_argument("--model", default="final", help=MODEL_HELP)
    p.add_argument("--device", default="auto", help="PyTorch device for the model (default: auto)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_trust_flag(p, TRUST_HELP)
    add_dataclass_arguments(p, EvalSpec, skip=("zones", "episodes", "repeats"))
    p.set_defaults(func=_record_command)
