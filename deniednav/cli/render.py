"""``deniednav render``: a PNG of the map from above beside the camera image."""

from __future__ import annotations

import argparse
import dataclasses
import errno
import os
from pathlib import Path
from typing import Any

import numpy as np

from deniednav.cli.flags import add_dataclass_arguments, argument_group, dataclass_from_args
from deniednav.cli.options import SEED, integer_in
from deniednav.envs.config import MAX_NUM_ENVS, EnvConfig
from deniednav.validation import MAX_SEED, check_writable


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


def add_render_parser(sub: Any) -> None:
    p = sub.add_parser("render", help="write a PNG of the world from above beside the camera image")
    argument_group(p, "output").add_argument(
        "--out", default="render.png", help="PNG file to write (default: render.png)"
    )
    g = argument_group(p, "picture", "which episode, and how far into it")
    g.add_argument(
        "--seed",
        type=SEED,
        default=0,
        help=f"episode seed: spawn, goal and zones, 0 to {MAX_SEED} (default: 0)",
    )
    g.add_argument(
        "--steps",
        type=integer_in(0, 1_000_000),
        default=0,
        help="steps of a forward drive before the picture, 0 to 1000000 (default: 0)",
    )
    g.add_argument(
        "--env-index",
        type=integer_in(0, MAX_NUM_ENVS - 1),
        default=0,
        help="which environment of a batch seeded --seed to draw (default: 0)",
    )
    add_dataclass_arguments(p, EnvConfig)
    p.set_defaults(func=_render_command)
