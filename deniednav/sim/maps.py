"""The map loader: map files (TOML or YAML) to validated :class:`~deniednav.sim.map_data.Map` values.

A map is a TOML or YAML file (SPEC 1.3). Both built-in maps (``td3`` and ``empty``) ship as TOML files in
``deniednav/sim/maps/``. :func:`load_map` accepts a built-in name or a path and validates everything at
load time, naming the offending entry in the error.
"""

from __future__ import annotations

import math
import numbers
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from deniednav.sim.geometry import free_points
from deniednav.sim.map_data import MATERIALS, Box, Circle, Map, Rect

__all__ = [
    "MAPS_DIR",
    "MapError",
    "builtin_maps",
    "load_map",
    "parse_map",
    "resolve_map",
]

MAPS_DIR = Path(__file__).parent / "maps"


class MapError(ValueError):
    """A map file that cannot be used; the message names the file and the entry."""


def builtin_maps() -> list[str]:
    """Names of the maps that ship with deniednav."""
    return sorted(p.stem for p in MAPS_DIR.glob("*.toml"))


def load_map(name_or_path: str | Path) -> Map:
    """Load a built-in map by name (``"td3"``, ``"empty"``) or a TOML / YAML map file by path."""
    path = resolve_map(name_or_path)
    try:
        if path.suffix == ".toml":
            data = tomllib.loads(path.read_text())
        else:
            import yaml

            data = yaml.safe_load(path.read_text())
    except Exception as exc:  # any parser's error becomes a MapError naming the file
        raise MapError(f"map file {path} cannot be parsed: {exc}") from exc
    if not isinstance(data, dict):
        raise MapError(f"map file {path}: expected a table of keys at the top level, got {type(data).__name__}")
    return parse_map(data, source=str(path))


def resolve_map(name_or_path: str | Path) -> Path:
    """The file of a built-in map name or a map file path; a ``MapError`` if it is neither or does not exist."""
    text = str(name_or_path)
    if text in builtin_maps():
        return MAPS_DIR / f"{text}.toml"
    path = Path(text)
    if path.suffix not in (".toml", ".yaml", ".yml"):
        raise MapError(f"map={text!r} is neither a built-in map {builtin_maps()} nor a .toml/.yaml/.yml file path")
    if not path.is_file():
        raise MapError(f"map file {path} does not exist")
    return path


_TOP_KEYS = {"name", "description", "spawn_bounds", "keep_in", "keepout", "clearance", "box", "circle"}
_BOX_KEYS = {"name", "center", "yaw_deg", "size", "z", "material"}
_CIRCLE_KEYS = {"name", "center", "radius", "z", "material"}


def parse_map(data: dict[str, Any], source: str = "<map>") -> Map:
    """Build and validate a :class:`Map` from the parsed contents of a map file."""
    _check_keys(data, _TOP_KEYS, source)
    boxes = tuple(_parse_box(entry, i, source) for i, entry in enumerate(data.get("box", [])))
    circles = tuple(_parse_circle(entry, i, source) for i, entry in enumerate(data.get("circle", [])))
    names = [b.name for b in boxes] + [c.name for c in circles]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise MapError(f"{source}: obstacle names must be unique, repeated: {duplicates}")
    spawn = _parse_bounds(data.get("spawn_bounds"), "spawn_bounds", source)
    keep_in = _parse_bounds(data.get("keep_in", data.get("spawn_bounds")), "keep_in", source)
    keepout = None
    if "keepout" in data:
        keepout = tuple(_parse_keepout(entry, i, source) for i, entry in enumerate(data["keepout"]))
    clearance = _number(data.get("clearance", 0.5), "clearance", source)
    if clearance < 0:
        raise MapError(f"{source}: clearance must be >= 0 m, got {clearance}")
    m = Map(
        name=str(data.get("name", Path(source).stem)),
        description=str(data.get("description", "")),
        boxes=boxes,
        circles=circles,
        spawn_bounds=spawn,
        keep_in=keep_in,
        keepout=keepout,
        clearance=clearance,
    )
    _check_free_space(m, source)
    return m


def _check_keys(entry: dict[str, Any], allowed: set[str], where: str) -> None:
    unknown = sorted(set(entry) - allowed)
    if unknown:
        raise MapError(f"{where}: unknown key(s) {unknown}; allowed: {sorted(allowed)}")


def _number(value: Any, what: str, where: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):  # numpy's numbers too
        raise MapError(f"{where}: {what} must be a number, got {value!r}")
    return float(value)


def _pair(value: Any, what: str, where: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise MapError(f"{where}: {what} must be a list of two numbers, got {value!r}")
    return _number(value[0], what, where), _number(value[1], what, where)


def _height(entry: dict[str, Any], where: str) -> tuple[float, float]:
    z0, z1 = _pair(entry.get("z"), "z", where)
    if not (0 <= z0 < z1):
        raise MapError(f"{where}: z must be [z0, z1] with 0 <= z0 < z1 [m], got {[z0, z1]}")
    return z0, z1


def _material(entry: dict[str, Any], where: str) -> str:
    if "material" not in entry:
        raise MapError(f"{where}: material is required; one of {list(MATERIALS)}")
    material = entry.get("material")
    if material not in MATERIALS:
        raise MapError(f"{where}: unknown material {material!r}; allowed: {list(MATERIALS)}")
    return str(material)


def _parse_box(entry: Any, index: int, source: str) -> Box:
    where = f"{source}: box #{index}" + (f" ({entry.get('name')!r})" if isinstance(entry, dict) else "")
    if not isinstance(entry, dict):
        raise MapError(f"{where}: expected a table, got {entry!r}")
    _check_keys(entry, _BOX_KEYS, where)
    length, thickness = _pair(entry.get("size"), "size", where)
    if not (length > 0 and thickness > 0 and math.isfinite(length) and math.isfinite(thickness)):
        raise MapError(f"{where}: size must be two positive finite lengths [m], got {[length, thickness]}")
    z0, z1 = _height(entry, where)
    return Box(
        name=str(entry.get("name", f"box_{index}")),
        center=_pair(entry.get("center"), "center", where),
        yaw=math.radians(_number(entry.get("yaw_deg", 0.0), "yaw_deg", where)),
        length=length,
        thickness=thickness,
        z0=z0,
        z1=z1,
        material=_material(entry, where),
    )


def _parse_circle(entry: Any, index: int, source: str) -> Circle:
    where = f"{source}: circle #{index}" + (f" ({entry.get('name')!r})" if isinstance(entry, dict) else "")
    if not isinstance(entry, dict):
        raise MapError(f"{where}: expected a table, got {entry!r}")
    _check_keys(entry, _CIRCLE_KEYS, where)
    radius = _number(entry.get("radius"), "radius", where)
    if not (radius > 0 and math.isfinite(radius)):
        raise MapError(f"{where}: radius must be a positive finite length [m], got {radius}")
    z0, z1 = _height(entry, where)
    return Circle(
        name=str(entry.get("name", f"circle_{index}")),
        center=_pair(entry.get("center"), "center", where),
        radius=radius,
        z0=z0,
        z1=z1,
        material=_material(entry, where),
    )


def _parse_bounds(value: Any, what: str, source: str) -> Rect:
    if not isinstance(value, (list, tuple)) or len(value) != 4:
        raise MapError(f"{source}: {what} must be [xmin, xmax, ymin, ymax] [m], got {value!r}")
    x0, x1, y0, y1 = (_number(v, what, source) for v in value)
    if not all(math.isfinite(v) for v in (x0, x1, y0, y1)) or x1 <= x0 or y1 <= y0:
        raise MapError(f"{source}: {what} must be finite with xmin < xmax and ymin < ymax, got {value!r}")
    return Rect(x0, x1, y0, y1)


def _parse_keepout(entry: Any, index: int, source: str) -> Rect:
    where = f"{source}: keepout #{index}"
    if not isinstance(entry, dict):
        raise MapError(f"{where}: expected a table with x and y intervals, got {entry!r}")
    _check_keys(entry, {"x", "y"}, where)
    x0, x1 = _pair(entry.get("x"), "x", where)
    y0, y1 = _pair(entry.get("y"), "y", where)
    if x1 <= x0 or y1 <= y0:
        raise MapError(f"{where}: intervals must be increasing, got x={[x0, x1]}, y={[y0, y1]}")
    return Rect(x0, x1, y0, y1)


def _check_free_space(m: Map, source: str) -> None:
    """Reject a map where no spawn point can ever be found (fully blocked spawn region)."""
    b = m.spawn_bounds
    xs, ys = np.meshgrid(np.linspace(b.x0, b.x1, 101), np.linspace(b.y0, b.y1, 101))
    free = free_points(m, xs.ravel(), ys.ravel())
    if free.mean() < 0.01:
        raise MapError(
            f"{source}: no free space: {free.mean():.1%} of the spawn bounds is outside every keep-out region, "
            "the keep_in bound and the obstacle clearance (at least 1 % is needed to place robot and goal)"
        )
