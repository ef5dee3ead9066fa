"""Before a run trains: its directory checked against the request, and the device it asks for."""

from __future__ import annotations

from deniednav.experiments.config import TrainConfig
from deniednav.experiments.run_dir import RunDir, RunState


def prepare_run(run: RunDir, config: TrainConfig, *, resume: bool, force: bool) -> RunState:
    """Check the directory against the request and return the state to start from."""
    if run.is_run() and not force:
        saved = TrainConfig.load(run.config)
        if not saved.same_run(config):
            raise ValueError(f"{run.path} holds a different run ({_differences(saved, config)}); choose another "
                             f"output directory, or pass --force to delete that run and start over")  # fmt: skip
        if not resume:
            raise ValueError(f"{run.path} already holds this run; pass --resume to continue it or --force to start "
                             "over")  # fmt: skip
        state = run.read_state()
        if state.checkpoint:
            run.checkpoint_files(state)  # a missing checkpoint is an error before anything is written
        return state
    if resume and not force:
        raise FileNotFoundError(f"there is no run to resume in {run.path} (no config.yaml)")
    if run.path.is_dir() and any(run.path.iterdir()) and not run.is_run() and not force:
        raise ValueError(f"{run.path} is not empty and is not a deniednav run; choose another output directory "
                         "or pass --force")  # fmt: skip
    run.clear()
    run.path.mkdir(parents=True, exist_ok=True)
    config.save(run.config)
    state = RunState()
    run.write_state(state)
    return state


def check_device(device: str) -> None:
    """A CUDA device on a machine without one is an error before the run directory is touched."""
    import torch

    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ValueError(f"device={device!r} was asked for, but PyTorch sees no CUDA GPU here; use cpu or auto")


def _differences(a: TrainConfig, b: TrainConfig) -> str:
    da, db = a.to_dict(), b.to_dict()
    diffs = []
    for key in da:
        if key == "out":
            continue
        if isinstance(da[key], dict):
            diffs += [f"{key}.{k}: {da[key][k]!r} there, {db[key].get(k)!r} asked" for k in da[key]
                      if da[key][k] != db[key].get(k)]  # fmt: skip
        elif da[key] != db[key]:
            diffs.append(f"{key}: {da[key]!r} there, {db[key]!r} asked")
    return "; ".join(diffs[:4]) or "different"
