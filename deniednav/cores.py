"""The CPU cores a job may use, and the PyTorch threads it picks from them.

PyTorch's own default is a thread per physical core of the machine, whether or not something else runs on them,
and OpenMP's default lets a thread that waits spin on its core. On a shared machine that is a trap: with the other
of two cores busy, TD3 trained 20x slower on two threads than on one (docs/performance.md, "Threads").
``import deniednav`` therefore asks OpenMP to let waiting threads sleep (:func:`passive_waits`, unless
``OMP_WAIT_POLICY`` is set already), which removes most of the penalty, and a deniednav job counts
the cores it may use (its CPU affinity and its cgroup's CPU quota), takes away the cores other work keeps busy
(the one-minute load average) and the cores its siblings take (``jobs`` side by side), and uses what is left,
at least one thread. ``--threads`` overrides the choice; a choice that oversubscribes the cores is warned about.
In a container the load average is the host's, so the choice errs towards fewer threads: give ``--threads``
there.
Nothing here imports torch until :func:`set_torch_threads` is called.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

WAIT_POLICY = "OMP_WAIT_POLICY"
"""OpenMP's setting of what a waiting thread does: ``active`` spins, ``passive`` sleeps. Read once, when the
OpenMP runtime loads (with PyTorch, or numba's OpenMP threading layer)."""
CGROUP_CPU_MAX = Path("/sys/fs/cgroup/cpu.max")
"""cgroup v2's CPU quota of this process's group (``max 100000`` when none; a container's ``--cpus``)."""


class OversubscribedWarning(UserWarning):
    """More PyTorch threads (times the jobs side by side) than the cores that are free for them."""


@dataclass(frozen=True)
class Cores:
    """What this process may use: ``usable`` cores, of which ``busy`` are kept busy by other work."""

    usable: int
    """Cores in this process's CPU affinity, capped by its cgroup's CPU quota [-]."""
    busy: int
    """Cores other processes keep busy: the one-minute load average, rounded, at most ``usable - 1`` [-]."""

    @property
    def free(self) -> int:
        """Cores left for this job and its siblings [-]."""
        return self.usable - self.busy


def passive_waits() -> None:
    """``OMP_WAIT_POLICY=passive`` unless the user set it: waiting OpenMP threads sleep instead of spinning on a
    core another thread needs. It takes effect only if no OpenMP runtime has loaded yet in this process."""
    os.environ.setdefault(WAIT_POLICY, "passive")


passive_waits()  # at import: deniednav/__init__.py imports this module before anything that loads OpenMP


def usable_cores() -> int:
    """Cores this process may run on: its CPU affinity, capped by a cgroup v2 CPU quota when one is set."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    quota = _cgroup_quota()
    return max(1, min(cores, quota)) if quota is not None else max(1, cores)


def _cgroup_quota() -> int | None:
    try:
        quota, period = CGROUP_CPU_MAX.read_text().split()[:2]
        return math.ceil(int(quota) / int(period))
    except (OSError, ValueError):  # no cgroup v2, no quota ("max"), or an unreadable file
        return None


def current_cores() -> Cores:
    """The usable cores and how many of them other work keeps busy now."""
    usable = usable_cores()
    try:
        load = os.getloadavg()[0]
    except OSError:  # not available on this platform
        load = 0.0
    return Cores(usable=usable, busy=min(usable - 1, max(0, round(load))))


def default_threads(jobs: int = 1, cores: Cores | None = None) -> int:
    """PyTorch threads for each of ``jobs`` jobs side by side: the free cores shared out, at least one."""
    if jobs < 1:
        raise ValueError(f"jobs={jobs!r}: the jobs side by side must be at least 1")
    cores = cores or current_cores()
    return max(1, cores.free // jobs)


THREADS_REMEDY = "use fewer --threads, or leave --threads out to let deniednav choose"


def oversubscription(
    threads: int, jobs: int = 1, cores: Cores | None = None, remedy: str = THREADS_REMEDY
) -> str | None:
    """A warning's text, ending with ``remedy``, when ``threads`` x ``jobs`` exceed the free cores, else None."""
    cores = cores or current_cores()
    if threads * jobs <= cores.free:
        return None
    side = f" x {jobs} jobs side by side" if jobs > 1 else ""
    return (
        f"{threads} PyTorch threads{side} on {cores.free} free of {cores.usable} usable cores ({cores.busy} kept busy "
        f"by other work): threads that wait for a core slow training down (docs/performance.md, Threads); {remedy}"
    )


def set_torch_threads(threads: int | None = None, jobs: int = 1) -> int:
    """Set PyTorch's CPU threads: ``threads`` when given (warning if it oversubscribes the free cores), else
    :func:`default_threads`. Returns the threads set."""
    cores = current_cores()
    if threads is None:
        threads = default_threads(jobs, cores)
    elif (message := oversubscription(threads, jobs, cores)) is not None:
        warnings.warn(message, OversubscribedWarning, stacklevel=2)
    import torch

    torch.set_num_threads(threads)
    return threads
