"""``deniednav evaluate`` and ``deniednav record``: a run's model on the fixed seeded episode sets, as records or a
video (GIF or MP4). Both take the same policy flags (--model, --modality, --policy-id, --device, --trust-model,
--threads) and the same evaluation flags."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from deniednav.cli.flags import GROUPS, add_dataclass_arguments, argument_group, dataclass_from_args
from deniednav.cli.options import add_threads, add_trust_flag, integer_in, set_threads
from deniednav.envs.config import MAX_NUM_ENVS

MODEL_HELP = "final, best, or the path of a checkpoint's model.zip (model.ckpt for DreamerV3) (default: final)"
TRUST_HELP = "let SB3 unpickle the model file instead of rebuilding its pickled entries"
SUMMARY_COLUMNS = ["eval_zone", "repeats", "success_mean", "success_se", "collision_mean", "timeout_mean"]
"""The columns of summary.csv that ``deniednav evaluate`` prints."""
RECORD_EPISODES = 1000
"""Most episodes ``deniednav record`` takes per zone size."""


def add_policy_arguments(p: argparse.ArgumentParser) -> None:
    """The run directory and the flags that say which of its models to load, how and under which name."""
    from deniednav.envs.config import MODALITIES

    p.add_argument("run_dir", help="the run directory (written by deniednav train)")
    g = argument_group(p, "policy", "which model of the run directory, and how it is loaded")
    g.add_argument("--model", default="final", help=MODEL_HELP)
    g.add_argument("--modality", choices=MODALITIES, help="refuse unless the run was trained on this modality")
    g.add_argument("--policy-id", help="the policy's name in the records and titles (default: the run's name)")
    g.add_argument("--device", default="auto", help="PyTorch device for the model: auto, cpu, cuda (default: auto)")
    add_trust_flag(g, TRUST_HELP)
    add_threads(g)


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
    from deniednav.evaluation.spec import EvalSpec

    p = sub.add_parser(
        "evaluate",
        help="evaluate a run's model on fixed seeded episode sets, into Parquet records",
        description="Evaluate a trained model with deterministic actions on every zone size x "
        "repeats x episodes, and write Parquet records and a summary to --out.",
    )
    add_policy_arguments(p)
    g = argument_group(p, "output")
    g.add_argument("--out", help="results directory to write (default: results/<policy id>)")
    g.add_argument("--force", action="store_true", help="replace an evaluation already in --out")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    g.add_argument(
        "--num-envs",
        type=integer_in(1, MAX_NUM_ENVS),
        default=100,
        help=f"environments run side by side, 1 to {MAX_NUM_ENVS}; the records do not depend on it (default: 100)",
    )
    add_dataclass_arguments(p, EvalSpec)
    p.set_defaults(func=_evaluate_command)


def _record_command(ns: argparse.Namespace) -> None:
    from deniednav.evaluation.spec import EvalSpec
    from deniednav.training.evaluate import record

    zones = ns.zones
    if ns.zone is not None:  # the former flag: one size
        if zones is not None:
            raise ValueError("--zone is the former name of --zones: give --zones only")
        print("deniednav record: note: --zone is deprecated; use --zones (one or more sizes)", file=sys.stderr)
        zones = [ns.zone]
    spec = dataclass_from_args(EvalSpec, ns)
    set_threads(ns.threads)
    path, frames = record(
        ns.run_dir,
        ns.out,
        episodes=ns.episodes,
        zones=[3.0] if zones is None else zones,
        spec=spec,
        model=ns.model,
        modality=ns.modality,
        policy_id=ns.policy_id,
        device=ns.device,
        format=ns.format,
        progress=not ns.no_progress,
        trusted=ns.trust_model,
    )
    print(f"wrote {path} ({frames} frames)")


def add_record_parser(sub: Any) -> None:
    from deniednav.evaluation.recording import FORMATS
    from deniednav.evaluation.spec import EvalSpec

    p = sub.add_parser(
        "record",
        help="write a GIF or MP4 video of a few evaluation episodes of a run's model",
        description="Drive the first episodes of the evaluation set at each zone size in turn and write them as a "
        "GIF or an MP4: the map from above with the zones, start, goal, path and Lidar rays, beside the camera "
        "image.",
    )
    add_policy_arguments(p)
    g = argument_group(p, "output")
    g.add_argument("--out", default="episodes.gif", help="the video file to write (default: episodes.gif)")
    g.add_argument(
        "--format",
        choices=FORMATS,
        help="gif or mp4 (H.264) (default: from the suffix of --out, gif when it has none)",
    )
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    e = argument_group(p, "evaluation", GROUPS["evaluation"])
    e.add_argument(
        "--episodes",
        type=integer_in(1, RECORD_EPISODES),
        default=3,
        help=f"episodes recorded at each zone size, 1 to {RECORD_EPISODES} (default: 3)",
    )
    e.add_argument(
        "--zones",
        type=float,
        nargs="+",
        metavar="Z",
        help="side of the evaluation denial zone [m], the episodes recorded at each in turn; 0 = clean (default: 3)",
    )
    e.add_argument("--zone", type=float, help=argparse.SUPPRESS)  # the former name, deprecated
    add_dataclass_arguments(p, EvalSpec, skip=("zones", "episodes", "repeats"))
    p.set_defaults(func=_record_command)
