"""``deniednav play``: drive the robot yourself with the keyboard, seeing what the agent sees."""

from __future__ import annotations

import argparse
from typing import Any

from deniednav.cli.flags import add_dataclass_arguments, argument_group, dataclass_from_args
from deniednav.cli.options import SEED
from deniednav.envs.config import EnvConfig
from deniednav.validation import MAX_SEED


def _play_command(ns: argparse.Namespace) -> None:
    from deniednav.viz.play import play

    episodes = play(dataclass_from_args(EnvConfig, ns), seed=ns.seed, speed=ns.speed)
    print(f"drove {episodes} episode(s)")


def add_play_parser(sub: Any) -> None:
    from deniednav.viz.play import KEYS

    p = sub.add_parser(
        "play",
        help="drive the robot with the keyboard in a window, seeing what the agent sees",
        description=f"Drive one robot yourself ({KEYS}). Every environment argument is a flag: "
        "drive into any zone and effect. Needs a display, and pygame.",
    )
    g = argument_group(p, "driving")
    g.add_argument("--seed", type=SEED, default=0, help=f"seed of the first episode, 0 to {MAX_SEED} (default: 0)")
    g.add_argument("--speed", type=float, default=1.0, help="simulated time per real time (default: 1)")
    add_dataclass_arguments(p, EnvConfig)
    p.set_defaults(func=_play_command)
