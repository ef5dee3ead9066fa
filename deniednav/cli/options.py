"""Argument types and flags several commands share: bounded integers, ``--seed``, ``--threads``, ``--trust-model``."""

from __future__ import annotations

import argparse
from typing import Any

from deniednav.validation import MAX_SEED

MAX_THREADS = 4096
"""Most PyTorch CPU threads ``--threads`` takes."""


def integer_in(minimum: int, maximum: int) -> Any:
    """An argparse ``type``: an integer in ``[minimum, maximum]``, else argparse's error naming the flag and the
    range (exit status 2, no traceback)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer in [{minimum}, {maximum}], got {text!r}") from None
        if not minimum <= value <= maximum:
            raise argparse.ArgumentTypeError(f"must be an integer in [{minimum}, {maximum}], got {text}")
        return value

    parse.__name__ = "integer"  # argparse's "invalid integer value" wording, should the type be named
    return parse


SEED = integer_in(0, MAX_SEED)
"""The type of every ``--seed``: what NumPy's global seeding (and so Stable-Baselines3) takes."""


def set_threads(threads: int | None) -> None:
    """PyTorch's CPU threads: ``--threads`` when given (warned about when it oversubscribes the free cores), else
    the cores this job may use that other work does not keep busy (:mod:`deniednav.cores`)."""
    from deniednav.cores import set_torch_threads

    set_torch_threads(threads)


def add_threads(p: argparse._ActionsContainer) -> None:
    """``--threads``: PyTorch's CPU threads (``p`` a parser or one of its argument groups)."""
    p.add_argument(
        "--threads",
        type=integer_in(1, MAX_THREADS),
        default=None,
        help=f"PyTorch CPU threads, 1 to {MAX_THREADS} (default: this job's cores that other work does not keep "
        "busy, at least 1; docs/performance.md)",
    )


def add_trust_flag(p: argparse._ActionsContainer, what: str) -> None:
    """``--trust-model``: the user trusts whoever wrote the files this command loads (docs/security.md)."""
    from deniednav.trust import TRUST_FLAG

    text = f"{what}; this runs code from the file: only for files you trust (docs/security.md)"
    p.add_argument(TRUST_FLAG, dest="trust_model", action="store_true", help=text)
