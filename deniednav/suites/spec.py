"""An experiment suite as typed, frozen data: studies of training grids, the evaluations run on their policies, and
the budgets that scale them. A suite is read from a TOML or YAML file (or is the shipped ``paper`` suite) and
expanded into jobs by :mod:`deniednav.suites.jobs`. A relative map file path in a suite file (a grid's
``env.map``, an evaluation's ``map``) is relative to the suite file's folder.

A suite file, in TOML::

    name = "my-suite"
    description = "PPO against TD3 under Lidar noise"

    [[evaluations]]            # run on every policy of every study (unless a study names its own)
    name = "main"
    zones = [0, 3, 5, 7]       # any EvalSpec field but episodes and repeats, which come from the budget

    [[studies]]
    name = "noise"
    title = "Lidar noise study"

    [[studies.train]]          # a grid: every combination is one training job
    algos = ["td3", "ppo"]
    modalities = ["lidar"]
    zones = [0, 3]
    steps = 500000             # at the paper budget; other budgets scale it
    zone_steps = 100000        # for the runs trained with a zone

    [budgets.tiny]             # optional: budgets of the suite's own, beside paper, cpu and smoke
    preset = "smoke"
    ...
"""

from __future__ import annotations

import dataclasses
import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from deniednav.agents.params import ALGORITHMS
from deniednav.envs.config import MODALITIES
from deniednav.evaluation.spec import EvalSpec
from deniednav.sim.maps import builtin_maps
from deniednav.suites.budgets import BUDGETS, Budget
from deniednav.validation import check_fields, check_integer, check_members, is_number, plain

BUDGET_FIELDS_FROM_EVAL = ("episodes", "repeats")
"""EvalSpec fields a suite's evaluation may not set: the budget decides them."""


def _name(what: str, name: object) -> None:
    if not isinstance(name, str) or not name or not all(c.isalnum() or c in "-_" for c in name):
        raise ValueError(f"a {what} name must be letters, digits, '-' and '_', got {name!r}")


@dataclass(frozen=True)
class TrainGrid:
    """Training runs as a grid: every combination of the tuples below is one run."""

    algos: tuple[str, ...]
    """Algorithms: ``td3``, ``ppo``, ``recurrent_ppo``, ``dreamerv3``."""
    modalities: tuple[str, ...] = ("lidar",)
    """Observation modalities: ``lidar``, ``camera``, ``fusion``."""
    goals: tuple[str, ...] = ()
    """Goal modes, ``random`` or ``static``; empty = the paper's for each modality and algorithm."""
    zones: tuple[float, ...] = (0.0,)
    """Side of the training denial zone of the modality's sensor(s) [m]; 0 = trained clean."""
    learning_rates: tuple[float, ...] = ()
    """Learning rates; empty = the preset's."""
    seeds: tuple[int, ...] = (0,)
    """Training seeds."""
    steps: int = 500_000
    """Environment steps of each run at the ``paper`` budget; other budgets scale it."""
    zone_steps: int | None = None
    """Steps of the runs trained with a zone > 0 at the ``paper`` budget; None = ``steps``."""
    curriculum: float = 0.0
    """Share of each zone-trained run's steps over which its zones grow from nothing to full size; 0 = none."""
    curriculum_start: float = 0.0
    """Share of its steps before they start to grow (trained clean until then); start + curriculum <= 1."""
    env: Mapping[str, Any] = field(default_factory=dict)
    """Further EnvConfig fields of every run (``map``, ``lidar_effect``, ...)."""
    params: Mapping[str, Any] = field(default_factory=dict)
    """Further hyper-parameters of every run, over the preset's."""

    def __post_init__(self) -> None:
        check_members("algos", self.algos, ALGORITHMS)
        check_members("modalities", self.modalities, MODALITIES)
        check_members("goals", self.goals, ("random", "static"), empty=True)
        for name in ("zones", "learning_rates"):
            for value in getattr(self, name):
                if not is_number(value) or value < 0 or (name == "learning_rates" and value == 0):
                    raise ValueError(f"{name} must hold finite numbers > 0 (zones >= 0), got {value!r}")
        if not self.seeds:
            raise ValueError("seeds must not be empty")
        for seed in self.seeds:
            check_integer("seeds", seed, 0)
        check_integer("steps", self.steps, 1)
        if self.zone_steps is not None:
            check_integer("zone_steps", self.zone_steps, 1)
        for name in ("curriculum", "curriculum_start"):
            share = getattr(self, name)
            if not is_number(share) or not 0.0 <= share <= 1.0:
                raise ValueError(f"{name} must be a share of the steps in [0, 1], got {share!r}")
        if self.curriculum_start and not self.curriculum:
            raise ValueError("curriculum_start delays a curriculum: it needs curriculum > 0")
        if self.curriculum_start + self.curriculum > 1.0:
            raise ValueError(
                f"curriculum_start + curriculum must be at most 1 (the zones reach full size within "
                f"the run), got {self.curriculum_start} + {self.curriculum}"
            )
        for name in ("modality", "goal", "lidar_zone", "camera_zone"):
            if name in self.env:
                raise ValueError(f"env may not set {name!r}: the grid's modalities, goals and zones do")
        if "learning_rate" in self.params:
            raise ValueError("params may not set 'learning_rate': use learning_rates")
        if self.params.get("device", "cpu") not in ("cpu", "cuda"):
            raise ValueError(
                f"params.device must be 'cpu' or 'cuda' (a job on a GPU gets one of its own), got "
                f"{self.params['device']!r}"
            )

    def steps_for(self, zone: float) -> int:
        """The ``paper``-budget steps of the run trained on ``zone``."""
        return self.steps if zone == 0 or self.zone_steps is None else self.zone_steps


@dataclass(frozen=True)
class Evaluation:
    """An evaluation run on a study's policies: an :class:`EvalSpec` less the budget's episodes and repeats."""

    name: str
    """Its name, unique in the suite; the results directory of a policy's evaluation is named after it."""
    spec: EvalSpec
    """Zones, map, placement, effects, seed (episodes and repeats are set by the budget)."""
    modalities: tuple[str, ...] = MODALITIES
    """Only policies of these modalities get this evaluation."""

    def __post_init__(self) -> None:
        _name("evaluation", self.name)
        check_members("modalities", self.modalities, MODALITIES)


@dataclass(frozen=True)
class Study:
    """One study of the suite: its training runs, and which evaluations and report sections they get."""

    name: str
    """Its name (letters, digits, ``-`` and ``_``)."""
    train: tuple[TrainGrid, ...]
    """Its training runs; a run that several studies share is trained once."""
    title: str = ""
    """One line saying what it shows."""
    evaluations: tuple[str, ...] | None = None
    """Names of the suite's evaluations run on its policies; None = all of them."""
    paths: bool = False
    """Draw path plots of its policies in the report (when no study asks, every policy gets them)."""

    def __post_init__(self) -> None:
        _name("study", self.name)
        if not self.train:
            raise ValueError(f"study {self.name!r} has no training runs (train = [])")
        if self.evaluations is not None and not all(isinstance(e, str) for e in self.evaluations):
            raise ValueError(f"evaluations must be a list of evaluation names, got {list(self.evaluations)!r}")
        if not isinstance(self.paths, bool):
            raise ValueError(f"paths must be true or false, got {self.paths!r}")
        if not isinstance(self.title, str):
            raise ValueError(f"title must be a string, got {self.title!r}")


@dataclass(frozen=True)
class Suite:
    """A whole experiment: studies, the evaluations of their policies, and the budgets it can run at."""

    name: str
    """Its name; a results store holds one suite at one budget."""
    studies: tuple[Study, ...]
    """Its studies."""
    evaluations: tuple[Evaluation, ...]
    """Evaluations run on the studies' policies."""
    description: str = ""
    """What it is for."""
    budgets: Mapping[str, Budget] = field(default_factory=lambda: dict(BUDGETS))
    """The budgets it runs at: ``paper``, ``cpu``, ``smoke`` and any of its own."""

    def __post_init__(self) -> None:
        _name("suite", self.name)
        if not self.studies:
            raise ValueError(f"suite {self.name!r} has no studies")
        for what, names in (
            ("study", [s.name for s in self.studies]),
            ("evaluation", [e.name for e in self.evaluations]),
        ):
            repeated = sorted({n for n in names if names.count(n) > 1})
            if repeated:
                raise ValueError(f"suite {self.name!r} has more than one {what} named {repeated}")
        known = [e.name for e in self.evaluations]
        for study in self.studies:
            unknown = sorted(set(study.evaluations or ()) - set(known))
            if unknown:
                raise ValueError(f"study {study.name!r} asks for evaluations {unknown}; the suite has {known}")

    def budget(self, name: str) -> Budget:
        """The budget called ``name``, or a ``ValueError`` naming the suite's budgets."""
        if name not in self.budgets:
            raise ValueError(f"suite {self.name!r} has no budget {name!r}; choose one of {sorted(self.budgets)}")
        return self.budgets[name]

    def evaluations_of(self, study: Study) -> tuple[Evaluation, ...]:
        """The evaluations a study's policies get."""
        wanted = study.evaluations
        return tuple(e for e in self.evaluations if wanted is None or e.name in wanted)

    @classmethod
    def from_dict(cls, data: Any, source: str = "suite", folder: Path | str | None = None) -> Suite:
        """Build from plain data (a parsed file), naming any unknown key and where it is.

        A relative map file path (a grid's ``env.map``, an evaluation's ``map``) is taken relative to ``folder``
        (the suite file's), and made absolute; built-in map names stay names. Without ``folder``, relative to the
        working directory."""
        if not isinstance(data, dict):
            raise ValueError(f"{source} must be a mapping, got {type(data).__name__}")
        check_fields(cls, data, f"key(s) in {source}")
        values = dict(data)
        base = Path(folder if folder is not None else ".").absolute()
        values["studies"] = tuple(
            _study(s, f"{source}: studies[{i}]", base) for i, s in enumerate(_list(data, "studies"))
        )
        values["evaluations"] = tuple(
            _evaluation(e, f"{source}: evaluations[{i}]", base) for i, e in enumerate(_list(data, "evaluations"))
        )
        budgets = data.get("budgets") or {}
        if not isinstance(budgets, dict):
            raise ValueError(f"{source}: budgets must be a table of budgets, got {type(budgets).__name__}")
        for key in budgets:
            _name("budget", key)
        values["budgets"] = {**BUDGETS, **{str(k): _budget(v, f"{source}: budgets.{k}") for k, v in budgets.items()}}
        for key in ("name", "description"):
            if key in values and not isinstance(values[key], str):
                raise ValueError(f"{source}: {key} must be a string, got {values[key]!r}")
        return _build(cls, values, source)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (lists, not tuples), the inverse of :meth:`from_dict`."""
        data = dataclasses.asdict(self)
        data["evaluations"] = [
            {"name": e.name, "modalities": list(e.modalities), **e.spec.to_dict()} for e in self.evaluations
        ]
        for key in BUDGET_FIELDS_FROM_EVAL:
            for evaluation in data["evaluations"]:
                evaluation.pop(key)
        data["budgets"] = {k: dataclasses.asdict(v) for k, v in self.budgets.items() if BUDGETS.get(k) != v}
        return plain(data)


SUITES_DIR = Path(__file__).parent / "shipped"
"""The suites shipped with deniednav, one file each."""


def shipped_suites() -> list[str]:
    """The names of the shipped suites (``paper``)."""
    return sorted(p.stem for p in SUITES_DIR.glob("*.toml"))


def load_suite(ref: str | Path) -> Suite:
    """A shipped suite by name (``paper``), or a suite file by path."""
    if str(ref) in shipped_suites():
        return load_suite_file(SUITES_DIR / f"{ref}.toml")
    if Path(ref).suffix not in (".toml", ".yaml", ".yml"):
        raise ValueError(
            f"unknown suite {str(ref)!r}: name a shipped suite {shipped_suites()} or a .toml / .yaml suite file"
        )
    return load_suite_file(ref)


def load_suite_file(path: Path | str) -> Suite:
    """Read a suite from a ``.toml``, ``.yaml`` or ``.yml`` file; a broken file is a ``ValueError`` naming it."""
    path = Path(path)
    if path.suffix not in (".toml", ".yaml", ".yml"):
        raise ValueError(f"a suite file must be .toml, .yaml or .yml, got {path}")
    if not path.is_file():
        raise FileNotFoundError(f"no suite file at {path}")
    try:
        text = path.read_text()
        data = tomllib.loads(text) if path.suffix == ".toml" else yaml.safe_load(text)
    except OSError as exc:
        raise ValueError(f"cannot read the suite file {path}: {exc}") from exc
    except (tomllib.TOMLDecodeError, yaml.YAMLError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path} is not a valid {path.suffix[1:].upper()} file: {exc}") from exc
    return Suite.from_dict(data, str(path), path.parent)


# ------------------------------------------------------------------------------------------------ parsing


def _map_path(ref: Any, base: Path) -> Any:
    """A map file path made absolute against ``base``; a built-in map name (or anything else) as it is."""
    if not isinstance(ref, str) or ref in builtin_maps() or Path(ref).suffix not in (".toml", ".yaml", ".yml"):
        return ref
    return os.path.normpath(base / Path(ref).expanduser())


def _study(data: Any, source: str, base: Path) -> Study:
    if not isinstance(data, dict):
        raise ValueError(f"{source} must be a table, got {type(data).__name__}")
    check_fields(Study, data, f"key(s) in {source}")
    values = dict(data)
    values["train"] = tuple(_grid(g, f"{source}.train[{i}]", base) for i, g in enumerate(_list(data, "train")))
    if values.get("evaluations") is not None:
        values["evaluations"] = tuple(_list(data, "evaluations"))
    return _build(Study, values, source)


def _grid(data: Any, source: str, base: Path) -> TrainGrid:
    if not isinstance(data, dict):
        raise ValueError(f"{source} must be a table, got {type(data).__name__}")
    check_fields(TrainGrid, data, f"key(s) in {source}")
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
    for key in ("algos", "modalities", "goals", "zones", "learning_rates", "seeds"):
        if isinstance(values.get(key), (str, int, float)):
            values[key] = (values[key],)
    values["zones"] = tuple(
        float(z) if isinstance(z, int) and not isinstance(z, bool) else z for z in values.get("zones", (0.0,))
    )
    for key in ("env", "params"):
        if not isinstance(values.get(key, {}), dict):
            raise ValueError(f"{source}: {key} must be a table, got {values[key]!r}")
    env: dict[str, Any] = dict(values.get("env", {}))
    if "map" in env:
        values["env"] = {**env, "map": _map_path(env["map"], base)}
    return _build(TrainGrid, values, source)


def _evaluation(data: Any, source: str, base: Path) -> Evaluation:
    if not isinstance(data, dict):
        raise ValueError(f"{source} must be a table, got {type(data).__name__}")
    values = dict(data)
    name, modalities = values.pop("name", None), values.pop("modalities", MODALITIES)
    if name is None:
        raise ValueError(f"{source} needs a name")
    if "map" in values:
        values["map"] = _map_path(values["map"], base)
    fixed = sorted(set(values) & set(BUDGET_FIELDS_FROM_EVAL))
    if fixed:
        raise ValueError(f"{source} sets {fixed}: the budget decides the episodes and repeats of every evaluation")
    try:
        spec = EvalSpec.from_kwargs(**values)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{source}: {exc}") from exc
    if isinstance(modalities, str):
        modalities = (modalities,)
    elif isinstance(modalities, (list, tuple)):
        modalities = tuple(modalities)
    return _build(Evaluation, {"name": name, "spec": spec, "modalities": modalities}, source)


def _budget(data: Any, source: str) -> Budget:
    if not isinstance(data, dict):
        raise ValueError(f"{source} must be a table, got {type(data).__name__}")
    check_fields(Budget, data, f"key(s) in {source}")
    values = dict(data)
    if isinstance(values.get("gpu_jobs"), list):
        values["gpu_jobs"] = tuple(values["gpu_jobs"])
    return _build(Budget, values, source)


def _build(cls: Any, values: dict[str, Any], source: str) -> Any:
    """``cls(**values)``, with a missing field or a bad value named with where it is."""
    required = [
        f.name
        for f in dataclasses.fields(cls)
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    ]
    missing = [name for name in required if name not in values]
    if missing:
        raise ValueError(f"{source} lacks {missing}")
    try:
        return cls(**values)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{source}: {exc}") from exc


def _list(data: dict[str, Any], key: str) -> list[Any]:
    value = data.get(key, [])
    if isinstance(value, str) or not isinstance(value, (list, tuple)):
        raise ValueError(f"{key} must be a list, got {value!r}")
    return list(value)
