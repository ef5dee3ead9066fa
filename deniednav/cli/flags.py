"""Command-line flags generated from typed dataclasses, and ``KEY=VALUE`` overrides: what the commands of
``deniednav.cli`` are built from, so that the command line and the Python API cannot drift apart."""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import itertools
import types
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Any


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
        if dataclasses.is_dataclass(next(iter(args), None)):  # a tuple of tables: read from a file
            tables_help = f"a TOML or YAML file of [[{f.name}]] tables: {docs.get(f.name, '')}"
            parser.add_argument(f"{flag}-file", dest=f"{f.name}_file", metavar="FILE", default=None, help=tables_help)
        elif hint is bool:
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, default=None, help=help_text)
        elif _is_tuple(hint, args):
            number = float if f.name != "image_size" else int
            parser.add_argument(flag, nargs="+", type=number, default=None, metavar="N", help=help_text)
        elif hint in (int, float, str):
            parser.add_argument(flag, type=hint, default=None, help=help_text)
        else:
            raise TypeError(f"no command-line type for {cls.__name__}.{f.name}: {hint}")
    for name, help_text in getattr(cls, "CLI_EXTRAS", {}).items():  # keyword arguments of from_kwargs, not fields
        parser.add_argument("--" + name.replace("_", "-"), default=None, help=help_text)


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
