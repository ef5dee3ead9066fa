"""``deniednav.train(config) -> Path``: train one run into its directory, or resume it. The CLI calls this.

Every algorithm runs the same steps; what differs (Stable-Baselines3 or sheeprl) is the run's backend
(:mod:`deniednav.training.backends`), chosen once from the algorithm.
"""

from __future__ import annotations

from pathlib import Path

from deniednav.training.backends import backend_for
from deniednav.training.config import TrainConfig
from deniednav.training.prepare import RunSession, check_device
from deniednav.training.run_dir import RunDir


def train(
    config: TrainConfig, *, resume: bool = False, force: bool = False, progress: bool = True, trusted: bool = False
) -> Path:
    """Train ``config`` into ``config.run_dir`` and return that directory.

    A directory that already holds a run is refused, unless ``resume`` (continue the same run from its last
    checkpoint to the same total; a finished run is returned as it is) or ``force`` (delete that run's files and
    start over: deletes what that run's manifest lists, nothing else). The run directory is locked while training:
    a second process training the same directory is refused. The environments and the model are built before
    anything is written, and a new run that fails before its first checkpoint is undone, so the corrected command
    starts afresh. ``trusted`` lets a resumed run unpickle its checkpoint (a ``replay_buffer.pkl`` of older
    deniednav versions, an earlier deniednav's DreamerV3 buffer; ``--trust-model``, docs/security.md).
    """
    check_device(config.params.device)
    backend = backend_for(config.algo)
    run = RunDir(config.run_dir, config.algo)
    with RunSession(run) as session:  # locked; a new run that fails before its first checkpoint is undone
        backend.check(config, run)
        start = session.check(config, resume=resume, force=force)
        if start.state.status == "done":
            print(f"{run.path} is already trained to {start.state.steps} steps; nothing to do")
            return run.path
        with backend.learner(config, run, start.state, trusted) as learner:  # nothing written before it is built
            learner.learn(session.begin(config, start), progress)
    return run.path
