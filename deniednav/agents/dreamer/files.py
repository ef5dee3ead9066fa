"""DreamerV3's files as data (docs/security.md): checkpoints and replay buffers load with ``weights_only=True``.

sheeprl saves a checkpoint with ``torch.save`` (state dicts of tensors, numbers, the observation layout) and its
replay buffer as a pickle of its buffer objects, and loads both with ``weights_only=False``, which runs whatever
the pickle names. deniednav therefore loads them itself: a checkpoint with ``weights_only=True``, and the replay
buffer from the plain form :func:`save_buffer` writes (tensors, numbers and strings, no class), rebuilding
sheeprl's buffer objects from it. A file that needs more than that (a crafted one, or a buffer pickled by deniednav
before it saved them as data) is an :class:`~deniednav.trust.UntrustedFileError` unless ``trusted``.
"""

from __future__ import annotations

import pickle
import pickletools
import re
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from deniednav.trust import UntrustedFileError

BUFFER_FORMAT = "deniednav.sheeprl_buffer/1"
"""The ``format`` entry of a replay buffer saved by :func:`save_buffer`."""
BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")
"""numpy's bit generators a buffer's random generator may be rebuilt with."""


class _LegacyBufferFiles:
    """Stands for ``sheeprl.utils.fs.BufferFiles`` (a list of paths) in checkpoints deniednav wrote before it stopped
    saving one: unpickled as a plain list, so the checkpoint loads with ``weights_only=True``."""

    def __new__(cls, *args: Any) -> Any:
        return []


LEGACY_GLOBALS: list[Callable[..., Any] | tuple[Callable[..., Any], str]] = [
    (_LegacyBufferFiles, "sheeprl.utils.fs.BufferFiles")
]
"""What ``weights_only`` loading needs beyond tensors, for the checkpoints of earlier deniednav runs."""


def load_checkpoint(path: Path, *, trusted: bool = False) -> Any:
    """``torch.load`` of ``path`` with ``weights_only=True``; a file that names other Python objects is refused
    (:class:`UntrustedFileError`), or loaded as a pickle if ``trusted``. Other errors (a corrupt file) propagate."""
    import torch

    try:
        with torch.serialization.safe_globals(LEGACY_GLOBALS):
            return torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        if "Unsupported operand" in str(exc):  # not a pickle torch writes: a corrupt or foreign file
            raise
        if not trusted:
            raise UntrustedFileError(path, f"pickled Python objects ({_culprit(exc)})") from None
    return torch.load(path, map_location="cpu", weights_only=False)


def _culprit(exc: Exception) -> str:
    """What ``weights_only`` loading refused, as torch names it."""
    for pattern in (r"GLOBAL ([\w.]+)", r"unrecognized function (\S+)", r"but got (<[^>]+>)"):
        if found := re.search(pattern, str(exc)):
            return found.group(1)
    return "objects that weights_only loading refuses"


def pickled_globals(path: Path) -> set[str]:
    """The Python objects a ``torch.save`` file's pickle names (``module name``), read without unpickling it."""
    with zipfile.ZipFile(path) as archive:
        (name,) = [n for n in archive.namelist() if n.endswith("/data.pkl") or n == "data.pkl"]
        data = archive.read(name)
    found: set[str] = set()
    strings: list[str] = []
    for op, arg, _ in pickletools.genops(data):
        if op.name == "GLOBAL":
            found.add(str(arg))
        elif op.name == "STACK_GLOBAL" and len(strings) >= 2:
            found.add(f"{strings[-2]} {strings[-1]}")
        if isinstance(arg, str):
            strings.append(arg)
    return found


def check_buffer(path: Path, *, trusted: bool = False) -> None:
    """Refuse, before a resume writes anything, a replay buffer that would be loaded as a pickle of objects
    (:class:`UntrustedFileError`, unless ``trusted``); a file that is not a ``torch.save`` archive is a
    ``ValueError``."""
    try:
        names = pickled_globals(path)
    except (zipfile.BadZipFile, ValueError, KeyError) as exc:
        raise ValueError(f"{path} is not a DreamerV3 replay buffer (it cannot be read: {exc})") from exc
    foreign = sorted(n for n in names if not n.startswith(("torch", "collections OrderedDict")))
    if foreign and not trusted:
        raise UntrustedFileError(path, f"a pickled replay buffer ({', '.join(foreign[:3])})")


def save_buffer(replay_buffer: Any, path: Path) -> None:
    """Save sheeprl's DreamerV3 replay buffer (an ``EnvIndependentReplayBuffer`` of in-memory
    ``SequentialReplayBuffer``) as tensors, numbers and strings: :func:`load_buffer` rebuilds it."""
    import torch
    from sheeprl.data.buffers import EnvIndependentReplayBuffer, SequentialReplayBuffer

    if type(replay_buffer) is not EnvIndependentReplayBuffer or any(
        type(b) is not SequentialReplayBuffer or b.is_memmap for b in replay_buffer.buffer
    ):
        raise TypeError(
            f"cannot save a {type(replay_buffer).__name__} as data: deniednav saves the in-memory "
            "EnvIndependentReplayBuffer of SequentialReplayBuffer of sheeprl's DreamerV3"
        )
    outer = {k: v for k, v in vars(replay_buffer).items() if k != "_buf"}
    data = {"format": BUFFER_FORMAT, "state": _encode(outer), "buffers": [_encode(vars(b)) for b in replay_buffer._buf]}
    torch.save(data, path)


def load_buffer(path: Path, *, trusted: bool = False) -> Any:
    """The replay buffer :func:`save_buffer` saved at ``path``. A buffer pickled by an earlier deniednav loads only
    if ``trusted`` (:class:`UntrustedFileError`); a broken one is a ``ValueError`` naming the file."""
    from sheeprl.data.buffers import EnvIndependentReplayBuffer, SequentialReplayBuffer

    try:
        data = load_checkpoint(path, trusted=trusted)
    except UntrustedFileError:
        raise UntrustedFileError(path, "a pickled replay buffer") from None
    except Exception as exc:  # torch.load raises many kinds on a corrupt file
        raise ValueError(f"{path} is not a DreamerV3 replay buffer (it cannot be read: {exc})") from exc
    if isinstance(data, EnvIndependentReplayBuffer):  # pickled by an earlier deniednav, and trusted
        return data
    if not isinstance(data, dict) or data.get("format") != BUFFER_FORMAT:
        raise ValueError(f"{path} is not a DreamerV3 replay buffer saved by deniednav (format {BUFFER_FORMAT!r})")
    try:
        replay_buffer = EnvIndependentReplayBuffer.__new__(EnvIndependentReplayBuffer)
        state = _decode(data["state"])
        _check_in_memory(path, state)
        vars(replay_buffer).update(state)
        buffers = []
        for state in data["buffers"]:
            buffer = SequentialReplayBuffer.__new__(SequentialReplayBuffer)
            state = _decode(state)
            _check_in_memory(path, state)
            buffer.__setstate__(state)  # as unpickling does: sheeprl restarts the online queue there
            buffers.append(buffer)
        replay_buffer._buf = buffers
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ValueError(f"{path} is not a DreamerV3 replay buffer saved by deniednav: {exc}") from exc
    return replay_buffer


def _check_in_memory(path: Path, state: Any) -> None:
    """deniednav's runs keep their buffers in memory (``buffer.memmap=False``): a state that asks for a memory map
    would open files at paths the buffer file names, so it is refused."""
    if not isinstance(state, dict) or state.get("_memmap"):
        raise ValueError(
            f"{path} is not a DreamerV3 replay buffer saved by deniednav: it asks for a memory-mapped "
            "buffer (deniednav's runs keep theirs in memory)"
        )


def _encode(value: Any) -> Any:
    """``value`` as tensors, numbers, strings, lists and dicts, with tags for what is rebuilt from them."""
    import numpy as np
    import torch

    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, np.ndarray):
        return {"__ndarray__": torch.from_numpy(np.ascontiguousarray(value))}
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.random.Generator):
        return {"__generator__": _encode(value.bit_generator.state)}
    if isinstance(value, Path):
        return {"__path__": str(value)}
    if isinstance(value, tuple):
        return {"__tuple__": [_encode(v) for v in value]}
    if isinstance(value, list):
        return [_encode(v) for v in value]
    if isinstance(value, dict) and all(isinstance(k, str) and not k.startswith("__") for k in value):
        return {k: _encode(v) for k, v in value.items()}
    raise TypeError(f"cannot save a {type(value).__name__} of the replay buffer as data")


def _decode(value: Any) -> Any:
    """The inverse of :func:`_encode`."""
    import numpy as np
    import torch

    if isinstance(value, list):
        return [_decode(v) for v in value]
    if not isinstance(value, dict):
        if isinstance(value, torch.Tensor):
            raise TypeError("a tensor outside an array")
        return value
    if "__ndarray__" in value:
        return value["__ndarray__"].numpy()
    if "__generator__" in value:
        state = _decode(value["__generator__"])
        if state.get("bit_generator") not in BIT_GENERATORS:
            raise ValueError(f"unknown bit generator {state.get('bit_generator')!r}")
        generator = np.random.Generator(getattr(np.random, state["bit_generator"])())
        generator.bit_generator.state = state
        return generator
    if "__path__" in value:
        return Path(value["__path__"])
    if "__tuple__" in value:
        return tuple(_decode(v) for v in value["__tuple__"])
    return {k: _decode(v) for k, v in value.items()}
