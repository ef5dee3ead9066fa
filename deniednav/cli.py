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
    kwargs = dict(fixed)
    for f in dataclasses.fields(cls):
        value = getattr(ns, f.name, None)
        if value is None or f.name in kwargs:
            continue
        if isinstance(value, list):
            value = tuple(value) if len(value) > 1 or f.name != "image_size" else value[0]
        kwargs[f.name] = value
    return cls.from_kwargs(**kwargs) if hasattr(cls, "from_kwargs") else cls(**kwargs)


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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    ns = parser.parse_args(argv)
    try:
        ns.func(ns)
    except (ValueError, TypeError, FileNotFoundError) as exc:
        print(f"deniednav {ns.command}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
