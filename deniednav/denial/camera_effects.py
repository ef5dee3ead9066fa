"""Camera denial effects: pure functions of (images, inside mask) -> new images (SPEC 4.3)."""

from __future__ import annotations

import numpy as np


def blackout(images: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """The reference ``fail`` effect: every pixel of an image taken inside a zone is 0.

    Returns ``images`` itself when no environment is inside (nothing to change), else a new array.
    """
    if not inside.any():
        return images
    out = images.copy()
    out[inside] = 0
    return out


def perturb_camera(effect: str, images: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """Apply the named camera effect to the images of environments inside their camera zone."""
    if effect == "blackout":
        return blackout(images, inside)
    raise ValueError(f"camera_effect={effect!r} is not allowed; choose one of ['blackout']")
