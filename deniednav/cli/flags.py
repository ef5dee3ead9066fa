"""Command-line flags generated from typed dataclasses, and ``KEY=VALUE`` overrides: what the commands of
``deniednav.cli`` are built from, so that the command line and the Python API cannot drift apart."""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import itertools
import re
import types
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Any

ROLE = re.compile(r":[a-z]+:`(~?)([^`<]+?)(?:\s*<[^>]*>)?`")
"""A Sphinx role (``:class:`~a.b.C```, ``:mod:`a.b```): its target, the last part only after a ``~``."""

FIELD = re.compile(r"``([a-z_]+)``")
"""A name in double backticks: a field's name, in a field's docstring."""

DENIAL_FIELDS = (
    "lidar_zone",
    "camera_zone",
    "goal_zone",
    "zone_placement",
    "zone_center",
    "zone_falloff",
    "lidar_effect",
    "lidar_effect_std",
    "camera_effect",
    "goal_effect",
    "denial_preset",
    "zones",
    "health_flags",
)
"""The fields of :class:`~deniednav.envs.config.EnvConfig` listed under "denial" in ``--help``; the others under
"environment"."""

GROUPS = {
    "environment": "the task: observation, map, goal, episode length and sensors (every flag is a keyword "
    "argument of the environments)",
    "denial": "where sensors are denied and what a zone does to them (docs/denial.md)",
    "evaluation": "the conditions (zone sizes) and the seeded episode sets the policy runs on",
}
"""The argument groups the dataclass flags are listed in, with their one-line description."""


def plain_text(doc: str) -> str:
    """A docstring as plain text for ``--help``: whitespace collapsed, ````x```` as x, ``:class:`~a.b.C``` as C
    and ``:mod:`a.b``` as a.b."""
    text = " ".join(doc.split())
    text = ROLE.sub(lambda m: m.group(2).rsplit(".", 1)[-1] if m.group(1) else m.group(2), text)
    return text.replace("``", "")


def field_docs(cls: type) -> dict[str, str]:
    """The docstring under each field of a dataclass, read from its source, as plain text (:func:`plain_text`);
    another field named in it (````zone_center````) is named by its flag (--zone-center)."""
    flags = {f.name: "--" + f.name.replace("_", "-") for f in dataclasses.fields(cls) if "_" in f.name}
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
            text = FIELD.sub(lambda m: flags.get(m.group(1), m.group(0)), nxt.value.value)
            docs[node.target.id] = plain_text(text)
    return docs


def closed_sets() -> dict[str, tuple[str, ...]]:
    """The allowed values of the string fields that take one of a closed set, by field name, read from the code
    that checks them (the same name means the same thing in every dataclass)."""
    from deniednav.denial.effect_params import PRESETS
    from deniednav.envs.config import GOAL_MODES, GOAL_REFERENCES, MODALITIES, ZONE_PLACEMENTS
    from deniednav.envs.profiles import PROFILES
    from deniednav.evaluation.spec import DENIED

    return {
        "modality": MODALITIES,
        "goal": GOAL_MODES,
        "goal_reference": GOAL_REFERENCES,
        "zone_placement": ZONE_PLACEMENTS,
        "denied": DENIED,
        "denial_preset": tuple(sorted(PRESETS)),
        "profile": tuple(sorted(PROFILES)),
    }


def effect_names(sensor: str) -> tuple[str, ...]:
    """The names of ``sensor``'s effects in the registry."""
    from deniednav.denial.registry import names

    return names(sensor)


def effect_type(sensor: str) -> Any:
    """An argparse ``type`` for ``--<sensor>-effect``: one of the sensor's effects in the registry, as ``NAME`` or
    ``NAME(key=value, ...)``; else argparse's error naming the allowed names (exit status 2, no traceback)."""
    from deniednav.envs.config import parse_sensor_effect

    allowed = effect_names(sensor)

    def parse(text: str) -> str:
        name = text.split("(", 1)[0].strip()
        if name not in allowed:
            raise argparse.ArgumentTypeError(
                f"invalid choice: {name!r} (choose from {', '.join(allowed)}; parameters as NAME(key=value, ...))"
            )
        try:
            parse_sensor_effect(sensor, text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return text

    parse.__name__ = f"{sensor} effect"
    return parse


def group_of(parser: argparse.ArgumentParser, cls: type, name: str) -> Any:
    """The argument group a field's flag is listed in: "environment" or "denial" for the environment's fields,
    "evaluation" for an evaluation's, the class's name for any other; made on first use."""
    if cls.__name__ == "EnvConfig":
        title = "denial" if name in DENIAL_FIELDS else "environment"
    elif cls.__name__ == "EvalSpec":
        title = "evaluation"
    else:
        title = cls.__name__
    return argument_group(parser, title, GROUPS.get(title))


def argument_group(parser: argparse.ArgumentParser, title: str, description: str | None = None) -> Any:
    """The parser's argument group ``title``, made (with ``description``) if it has none yet."""
    for group in parser._action_groups:
        if group.title == title:
            return group
    return parser.add_argument_group(title, description)


def add_dataclass_arguments(parser: argparse.ArgumentParser, cls: type, skip: Sequence[str] = ()) -> None:
    """One ``--flag`` per dataclass field, typed from its annotation, defaulting to the field's default, in the
    field's argument group (:func:`group_of`); a field with a closed set of values takes only those."""
    docs, choices = field_docs(cls), closed_sets()
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        group = group_of(parser, cls, f.name)
        flag = "--" + f.name.replace("_", "-")
        hint, default = hints[f.name], f.default
        doc = docs.get(f.name, "")
        if default is None:  # on the command line, None is a flag not given
            doc = re.sub(r"\bNone\b", "not given", doc)
        if f.name.endswith("_effect"):
            doc += f" Choices: {', '.join(effect_names(f.name.removesuffix('_effect')))}."
        help_text = f"{doc}{_default_text(default)}".replace("%", "%%")
        args = typing.get_args(hint)
        if isinstance(hint, types.UnionType) and type(None) in args and len(args) == 2:
            hint = next(a for a in args if a is not type(None))  # optional: unset means None
            args = typing.get_args(hint)
        if dataclasses.is_dataclass(next(iter(args), None)):  # a tuple of tables: read from a file
            tables_help = f"a TOML or YAML file of [[{f.name}]] tables: {docs.get(f.name, '')}"
            group.add_argument(f"{flag}-file", dest=f"{f.name}_file", metavar="FILE", default=None, help=tables_help)
        elif hint is bool:
            group.add_argument(flag, action=argparse.BooleanOptionalAction, default=None, help=help_text)
        elif _is_tuple(hint, args):
            number = float if f.name != "image_size" else int
            group.add_argument(flag, nargs="+", type=number, default=None, metavar="N", help=help_text)
        elif hint is str and f.name.endswith("_effect"):
            sensor = f.name.removesuffix("_effect")
            group.add_argument(flag, type=effect_type(sensor), default=None, metavar="EFFECT", help=help_text)
        elif hint is str and f.name in choices:
            group.add_argument(flag, choices=choices[f.name], default=None, help=help_text)
        elif hint in (int, float, str):
            group.add_argument(flag, type=hint, default=None, help=help_text)
        else:
            raise TypeError(f"no command-line type for {cls.__name__}.{f.name}: {hint}")
    for name, help_text in getattr(cls, "CLI_EXTRAS", {}).items():  # keyword arguments of from_kwargs, not fields
        group = group_of(parser, cls, name)
        text = plain_text(help_text).replace("%", "%%")
        group.add_argument("--" + name.replace("_", "-"), choices=choices.get(name), default=None, help=text)


def _default_text(default: Any) -> str:
    """`` (default: ...)`` as the value would be typed on the command line; nothing for a field without a default
    or whose docstring says what None means."""
    if default is None or default is dataclasses.MISSING:
        return ""
    if isinstance(default, bool):
        return " (default: on)" if default else " (default: off)"
    if isinstance(default, tuple):
        return f" (default: {' '.join(str(v) for v in default)})" if default else " (default: none)"
    if default == "":
        return " (default: none)"
    return f" (default: {default:g})" if isinstance(default, float) else f" (default: {default})"


def _is_tuple(hint: Any, args: tuple[Any, ...]) -> bool:
    """A tuple annotation, or a union holding one (``tuple[float, float] | float``)."""
    if typing.get_origin(hint) is tuple:
        return True
    return isinstance(hint, types.UnionType) and any(typing.get_origin(a) is tuple for a in args)


def dataclass_from_args(cls: type, ns: argparse.Namespace, **fixed: Any) -> Any:
    """Build the dataclass from parsed flags; flags left unset keep the field's default."""
    kwargs = {**given_fields(cls, ns), **fixed}
    return cls.from_kwargs(**kwargs) if hasattr(cls, "from_kwargs") else cls(**kwargs)


def given_fields(cls: type, ns: argparse.Namespace) -> dict[str, Any]:
    """The dataclass fields that were given as flags, with list values as the field expects them."""
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if getattr(ns, f"{f.name}_file", None):
            kwargs[f.name] = read_tables(getattr(ns, f"{f.name}_file"), f.name)
            continue
        value = getattr(ns, f.name, None)
        if value is None:
            continue
        if isinstance(value, list):
            value = tuple(value) if len(value) > 1 or f.name != "image_size" else value[0]
        kwargs[f.name] = value
    for name in getattr(cls, "CLI_EXTRAS", {}):
        if getattr(ns, name, None) is not None:
            kwargs[name] = getattr(ns, name)
    return kwargs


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


def read_tables(path: str, key: str) -> list[dict[str, Any]]:
    """The ``[[key]]`` tables of a TOML or YAML file (a YAML file may also be the list itself)."""
    import tomllib

    import yaml

    file = Path(path)
    if not file.is_file():
        raise FileNotFoundError(f"no {key} file at {file}")
    try:
        data = tomllib.loads(file.read_text()) if file.suffix == ".toml" else yaml.safe_load(file.read_text())
    except (tomllib.TOMLDecodeError, yaml.YAMLError, UnicodeDecodeError) as exc:
        raise ValueError(f"{file} is not a valid TOML or YAML file: {exc}") from exc
    tables = data.get(key) if isinstance(data, dict) else data
    if not isinstance(tables, list):
        raise ValueError(f"{file} must hold a list of {key} ([[{key}]] tables in TOML)")
    return tables
