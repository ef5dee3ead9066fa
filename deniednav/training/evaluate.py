"""Evaluate a run directory's model with the protocol and write a results directory (``deniednav evaluate``)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from deniednav.envs.config import MAX_NUM_ENVS, EnvConfig
from deniednav.evaluation.protocol import PolicyInfo, evaluate_policy
from deniednav.evaluation.results_dir import check_out, write_results
from deniednav.evaluation.rollout import Policy
from deniednav.evaluation.spec import EvalSpec
from deniednav.provenance import provenance
from deniednav.training.backends import backend_for
from deniednav.training.config import TrainConfig
from deniednav.training.prepare import check_device
from deniednav.training.run_dir import RunDir
from deniednav.validation import check_integer, check_writable

MODELS = ("final", "best")
"""Which model of a run directory to evaluate, besides a path to a checkpoint's ``model.zip`` (``model.ckpt``)."""


def load_run_policy(
    run_dir: Path | str,
    model: str = "final",
    modality: str | None = None,
    device: str = "auto",
    policy_id: str | None = None,
    trusted: bool = False,
) -> tuple[Any, PolicyInfo, Path]:
    """The trained model of a run directory, what the records say about it, and the model file.

    ``model`` is ``final``, ``best`` or the path of a ``model.zip`` (a ``.ckpt`` for DreamerV3). ``modality``, when
    given, must be the one the run was trained on. An SB3 model is loaded without unpickling anything from it,
    its pickled entries rebuilt from the run's ``config.yaml``; ``trusted`` lets SB3 unpickle them instead
    (docs/security.md).
    """
    run = RunDir(run_dir)
    if not run.path.is_dir():
        raise FileNotFoundError(f"no run directory at {run.path}")
    if not run.is_run():
        raise FileNotFoundError(f"{run.path} is not a run directory: it has no config.yaml (train one first)")
    config = TrainConfig.load(run.config)
    run = RunDir(run_dir, config.algo)
    if modality is not None and modality != config.env.modality:
        raise ValueError(
            f"{run.path} was trained on {config.env.modality!r} observations; it cannot be evaluated on "
            f"{modality!r} (drop --modality or pick a {modality} run)"
        )
    path = _model_path(run, model)
    policy = backend_for(config.algo).load_policy(config, run, path, device, trusted)
    info = PolicyInfo(policy_id or run.path.resolve().name, config.env, config.to_dict())
    return policy, info, path


def _model_path(run: RunDir, model: str) -> Path:
    if model not in MODELS:
        path = Path(model)
        if not path.is_file():
            raise FileNotFoundError(f"model {model!r} is neither one of {list(MODELS)} nor a model file")
        return path
    path = run.final_model if model == "final" else run.best_model
    if path.is_file():
        return path
    there = sorted(p.name for p in (run.final_model, run.best_model) if p.is_file())
    checkpoints = sorted(str(p.relative_to(run.path)) for p in run.checkpoints.glob(f"step_*/model{run.model_suffix}"))
    hint = (
        f"it has {there}; pass --model best"
        if there
        else f"it has checkpoints {checkpoints[-3:]}; pass --model PATH or finish training with --resume"
        if checkpoints
        else "it holds no model at all: train it first"
    )
    raise FileNotFoundError(f"{run.path} has no {path.name} ({hint})")


def evaluate(
    source: Path | str | Policy,
    spec: EvalSpec | None = None,
    out: Path | str | None = None,
    *,
    env: EnvConfig | None = None,
    model: str = "final",
    modality: str | None = None,
    policy_id: str | None = None,
    num_envs: int = 100,
    device: str = "auto",
    force: bool = False,
    progress: bool = True,
    trusted: bool = False,
) -> Path:
    """Evaluate a policy on every condition of ``spec`` and write the results directory ``out``.

    ``source`` is a run directory (its ``model``, ``final`` by default, is loaded) or any policy object with
    SB3's ``predict``; a policy object needs ``env``, the task it was trained on. ``out`` defaults to
    ``results/<policy id>``, the policy id to the run directory's name (``policy`` for an object). An existing
    evaluation in ``out`` is kept unless ``force``; it is replaced only once the new one is complete. Before any
    episode runs, ``num_envs`` (1 to ``MAX_NUM_ENVS``), the ``device`` and that ``out``'s parent takes files (the
    new evaluation is written beside ``out``, then swapped in) are checked.
    ``trusted`` lets the run's model file be unpickled (``--trust-model``, docs/security.md).
    """
    spec = spec or EvalSpec()
    check_integer("num_envs", num_envs, 1, MAX_NUM_ENVS)
    _check_device(device)
    run = RunDir(source) if isinstance(source, (str, Path)) else None
    if run is not None:
        name = policy_id or run.path.resolve().name
    else:
        if env is None:
            raise ValueError("evaluating a policy object needs env=EnvConfig(...): the task it was trained on")
        if modality is not None and modality != env.modality:
            raise ValueError(f"env has modality {env.modality!r}, but {modality!r} was asked for")
        name = policy_id or "policy"
        object_info = PolicyInfo(name, env)
    out_path = Path(out) if out is not None else Path("results") / name
    check_out(out_path, force)
    check_writable(out_path.parent, "--out", out_path)
    if run is not None:
        policy, info, model_path = load_run_policy(run.path, model, modality, device, name, trusted)
    else:
        policy, info, model_path = source, object_info, None
    start = time.perf_counter()
    records = evaluate_policy(policy, info, spec, num_envs=num_envs, progress=progress)
    meta = {
        "policy_id": info.policy_id,
        "run_dir": None if run is None else str(run.path),
        "model": None if model_path is None else str(model_path),
        "train_config": info.train_config,
        "spec": spec.to_dict(),
        "num_envs": num_envs,
        "wall_s": round(time.perf_counter() - start, 2),
        **provenance(),  # version, git commit, uncommitted changes
    }
    return write_results(out_path, records.episodes, records.steps, meta, None if run is None else run.episodes)


def _check_device(device: str) -> None:
    """The PyTorch device the model is loaded on: ``auto``, ``cpu``, ``cuda`` or ``cuda:N``, and a CUDA one only
    where PyTorch sees a GPU (as ``deniednav train`` refuses it)."""
    if not isinstance(device, str) or (device not in ("auto", "cpu", "cuda") and not device.startswith("cuda:")):
        raise ValueError(f"device={device!r} is not allowed; choose 'auto', 'cpu', 'cuda' or 'cuda:N'")
    check_device(device)


def record(
    source: Path | str | Policy,
    out: Path | str = "episodes.gif",
    *,
    env: EnvConfig | None = None,
    episodes: int = 3,
    zones: float | tuple[float, ...] | list[float] = 3.0,
    spec: EvalSpec | None = None,
    model: str = "final",
    modality: str | None = None,
    policy_id: str | None = None,
    device: str = "auto",
    format: str | None = None,
    progress: bool = True,
    trusted: bool = False,
    zone: float | None = None,
) -> tuple[Path, int]:
    """Write a video of the first ``episodes`` evaluation episodes at each zone size of ``zones`` in turn.

    ``source`` is what :func:`evaluate` takes: a run directory (its ``model`` loaded on ``device``) or any policy
    object with SB3's ``predict`` and ``env``, the task it was trained on. ``spec`` sets everything else of the
    episodes (map, effects, seed; its own zones and episode counts are not used). ``format`` is ``gif`` or
    ``mp4``, else ``out``'s suffix (gif for none). ``zone`` is the former name of ``zones`` (deprecated). Returns
    the file and its number of pictures: one at each spawn and one after every step.
    """
    import warnings

    from deniednav.evaluation.recording import record_episodes, video_format

    if zone is not None:
        warnings.warn("record(zone=...) is deprecated; use zones=", DeprecationWarning, stacklevel=2)
        zones = zone
    check_integer("episodes", episodes, 1)
    video_format(out, format)
    _check_device(device)
    sizes = list(zones) if isinstance(zones, (tuple, list)) else [zones]
    spec = EvalSpec.from_kwargs(**{**(spec or EvalSpec()).to_dict(), "zones": sizes})  # checks the sizes
    check_writable(Path(out).parent, "--out", out)
    if isinstance(source, (str, Path)):
        policy, info, _ = load_run_policy(source, model, modality, device, policy_id, trusted)
    else:
        if env is None:
            raise ValueError("recording a policy object needs env=EnvConfig(...): the task it was trained on")
        if modality is not None and modality != env.modality:
            raise ValueError(f"env has modality {env.modality!r}, but {modality!r} was asked for")
        policy, info = source, PolicyInfo(policy_id or "policy", env)
    return record_episodes(policy, info, spec, out, episodes=episodes, progress=progress, format=format)
