"""Camera denial effects: pure functions of (images, inside mask, ...) -> new images (SPEC 4.3 and beyond).

``images`` are (N, H, W, 3) uint8. Only the rows inside a zone change and the input is never modified, so the
images of environments outside their zone are bit-identical to the clean ones. Stochastic effects draw from the
environments' sensor-noise ``stream`` (:mod:`deniednav.sim.rng`), only for the rows inside. ``freeze`` and
``delay`` are :func:`deniednav.denial.history.freeze` and :func:`~deniednav.denial.history.delay`.
"""

from __future__ import annotations

import io
from functools import lru_cache
from typing import Any

import numba
import numpy as np

from deniednav.denial.effect_params import Blur, BrightnessContrast, CameraGaussian, Jpeg, RandomErase
from deniednav.denial.history import History, remembered
from deniednav.sim.rng import uniform

NOISE_TABLE = 1 << 20
"""Length of the camera noise texture (longer for images of more than half as many values)."""


def blackout(images: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """The reference ``fail`` effect: every pixel of an image taken inside a zone is 0.

    Returns ``images`` itself when no environment is inside (nothing to change), else a new array.
    """
    if not inside.any():
        return images
    out = images.copy()
    out[inside] = 0
    return out


def gaussian(
    images: np.ndarray, inside: np.ndarray, stream: np.ndarray, params: CameraGaussian, severity: np.ndarray
) -> np.ndarray:
    """N(0, std x severity) on every channel of every pixel of the rows inside, rounded and clipped to 0..255.

    ``severity`` (N,) is 1 at a zone's centre and 0 at its edge (:func:`deniednav.denial.zones.severity`), so the
    noise grows towards the centre as in the reference's alternative camera effect."""
    out = images.copy()
    flat = out.reshape(len(out), -1)
    _gaussian(flat, inside, stream, params.std, severity, _noise_table(max(NOISE_TABLE, 2 * flat.shape[1])))
    return out


@lru_cache(maxsize=4)
def _noise_table(size: int) -> np.ndarray:
    """``size`` standard normal numbers, fixed: each image's noise is a window of it at a random offset (a noise
    texture), which costs a read per pixel instead of a normal draw; at least twice an image, so windows vary."""
    return np.random.default_rng(20240101).standard_normal(size).astype(np.float32)


@numba.njit(cache=True, error_model="numpy")
def _gaussian(
    flat: np.ndarray, inside: np.ndarray, stream: np.ndarray, std: float, severity: np.ndarray, table: np.ndarray
) -> None:
    size = flat.shape[1]
    for i in range(flat.shape[0]):
        if inside[i]:
            s = np.float32(std * severity[i])
            start = int(uniform(stream, i, 0.0, table.shape[0] - size))
            for j in range(size):
                v = np.float32(flat[i, j]) + s * table[start + j] + np.float32(0.5)
                flat[i, j] = np.uint8(min(max(v, np.float32(0.0)), np.float32(255.0)))


def random_erase(images: np.ndarray, inside: np.ndarray, stream: np.ndarray, params: RandomErase) -> np.ndarray:
    """One rectangle of ``fraction`` of the area (the image's aspect ratio), placed uniformly in each image inside,
    is set to ``value``: two uniform draws per row inside."""
    out = images.copy()
    _, h, w, _ = images.shape
    eh = min(h, max(1, round(h * params.fraction**0.5)))
    ew = min(w, max(1, round(w * params.fraction**0.5)))
    _erase(out, inside, stream, eh, ew, params.value)
    return out


@numba.njit(cache=True, error_model="numpy")
def _erase(images: np.ndarray, inside: np.ndarray, stream: np.ndarray, eh: int, ew: int, value: int) -> None:
    h, w = images.shape[1], images.shape[2]
    for i in range(images.shape[0]):
        if inside[i]:
            top = min(int(uniform(stream, i, 0.0, h - eh + 1.0)), h - eh)
            left = min(int(uniform(stream, i, 0.0, w - ew + 1.0)), w - ew)
            images[i, top : top + eh, left : left + ew, :] = value


def brightness_contrast(images: np.ndarray, inside: np.ndarray, params: BrightnessContrast) -> np.ndarray:
    """``(x / 255 - 0.5) * contrast + 0.5 + brightness``, clipped to [0, 1] and back to 0..255 (rounded), for the
    rows inside; applied as a 256-entry lookup table."""
    out = images.copy()
    if inside.any():
        x = np.arange(256, dtype=np.float64) / 255.0
        lut = np.floor(np.clip((x - 0.5) * params.contrast + 0.5 + params.brightness, 0.0, 1.0) * 255.0 + 0.5)
        _lookup(out.reshape(len(out), -1), inside, lut.astype(np.uint8))
    return out


@numba.njit(cache=True, error_model="numpy")
def _lookup(flat: np.ndarray, inside: np.ndarray, lut: np.ndarray) -> None:
    for i in range(flat.shape[0]):
        if inside[i]:
            for j in range(flat.shape[1]):
                flat[i, j] = lut[flat[i, j]]


def blur(images: np.ndarray, inside: np.ndarray, params: Blur) -> np.ndarray:
    """A separable Gaussian blur of ``sigma`` pixels (kernel radius 3 sigma, edges repeated) on the rows inside."""
    out = images.copy()
    if inside.any():
        radius = max(1, int(np.ceil(3.0 * params.sigma)))
        taps = np.exp(-0.5 * (np.arange(-radius, radius + 1) / params.sigma) ** 2)
        taps /= taps.sum()
        x = images[inside].astype(np.float32)
        for axis in (1, 2):
            x = _convolve(x, taps.astype(np.float32), axis, radius)
        out[inside] = np.clip(np.floor(x + 0.5), 0, 255).astype(np.uint8)
    return out


def _convolve(x: np.ndarray, taps: np.ndarray, axis: int, radius: int) -> np.ndarray:
    pad = [(0, 0)] * x.ndim
    pad[axis] = (radius, radius)
    padded = np.pad(x, pad, mode="edge")
    n = x.shape[axis]
    acc = np.zeros_like(x)
    for k, tap in enumerate(taps):
        acc += tap * np.take(padded, np.arange(k, k + n), axis=axis)
    return acc


def jpeg(images: np.ndarray, inside: np.ndarray, params: Jpeg) -> np.ndarray:
    """Each image inside, encoded as JPEG at ``quality`` by Pillow and decoded again: real compression artefacts."""
    from PIL import Image

    out = images.copy()
    for i in np.flatnonzero(inside):
        buffer = io.BytesIO()
        Image.fromarray(images[i]).save(buffer, format="JPEG", quality=params.quality)
        buffer.seek(0)
        out[i] = np.asarray(Image.open(buffer).convert("RGB"))
    return out


def perturb_camera(
    name: str, params: Any, images: np.ndarray, inside: np.ndarray, stream: np.ndarray, severity: np.ndarray,
    history: History | None, index: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """Apply the camera effect ``name`` with its ``params`` to the images of the rows inside a zone."""
    if name == "blackout":
        return blackout(images, inside)
    if name == "gaussian":
        return gaussian(images, inside, stream, params, severity)
    if name == "random_erase":
        return random_erase(images, inside, stream, params)
    if name == "blur":
        return blur(images, inside, params)
    if name == "brightness_contrast":
        return brightness_contrast(images, inside, params)
    if name == "jpeg":
        return jpeg(images, inside, params)
    if name in ("freeze", "delay"):
        return remembered(name, params, images, inside, history, index)
    raise ValueError(f"no camera effect {name!r}")
