"""The one place numba's compile options are chosen: every kernel of deniednav is decorated with :func:`kernel`.

Kernels are cached on disk and use numpy's error model (a division by zero gives inf or NaN, as in numpy, instead
of raising), which keeps them free of exception checks in their loops.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba

BASE_OPTIONS: dict[str, Any] = {"cache": True, "error_model": "numpy"}
"""The options every kernel is compiled with."""


def kernel(*, inline: bool = False, fastmath: bool = False, nrt: bool = True) -> Callable[[Any], Any]:
    """``numba.njit`` with the project's options.

    ``inline``: inlined into its callers at the numba IR level (small helpers of hot loops). ``fastmath``: lets
    LLVM reorder floating-point arithmetic (only kernels checked against a slow reference use it). ``nrt=False``:
    compiled without numba's reference-counting runtime, for kernels that allocate nothing.
    """
    options = dict(BASE_OPTIONS)
    if fastmath:
        options["fastmath"] = True
    if not nrt:
        options["_nrt"] = False
    if inline:
        options["inline"] = "always"
    return numba.njit(**options)
