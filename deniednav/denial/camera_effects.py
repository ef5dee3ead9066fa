"""Camera denial effects (SPEC 4.3 and beyond): each changes, in place, the images of a batch taken inside a zone.

``images`` are (N, H, W, 3) uint8, owned by the caller (the environment's just-rendered batch), so only the rows
inside change and pay: the images of environments outside their zone stay bit-identical to the clean ones. Each
effect takes ``(params, images, inside, context)`` (:class:`~deniednav.denial.context.Context`); the stochastic
ones draw from ``context.stream``, only for the rows inside. ``freeze`` and ``delay`` are in
:mod:`deniednav.denial.memory_effects`.

The graded effects (:func:`deniednav.denial.registry.is_graded`) scale their strength by ``context.severity``, 0
to 1 per row (None: 1 everywhere): how deep the robot is in a zone that falls off from its centre.
"""

from __future__ import annotations

import io
from functools import lru_cache

import numpy as np

from deniednav.denial.context import Context
from deniednav.denial.effect_params import Blackout, Blur, BrightnessContrast, CameraGaussian, Jpeg, RandomErase
from deniednav.denial.history import rows_view
from deniednav.denial.zones import full_severity
from deniednav.jit import kernel
from deniednav.sim.rng import uniform

NOISE_TABLE = 1 << 20
"""Length of the camera noise texture (longer for images of more than half as many values)."""
NOISE_LEVELS = 32.0
"""The noise texture holds standard normal numbers times this, rounded to int8 (steps of 1/32 of a standard
deviation, clipped at +-3.97): a quarter of the memory of float32, so that it stays in cache beside the images."""


def blackout(params: Blackout, images: np.ndarray, inside: np.ndarray, context: Context) -> None:
    """The reference ``fail`` effect: every pixel of an image taken inside a zone is 0."""
    images[inside] = 0


def gaussian(params: CameraGaussian, images: np.ndarray, inside: np.ndarray, context: Context) -> None:
    """N(0, std x severity) on every channel of every pixel of the rows inside, rounded and clipped to 0..255.

    The severity is 1 at a zone's centre and 0 at its edge (:func:`deniednav.denial.zones.severity`), so the
    noise grows towards the centre as in the reference's alternative camera effect."""
    flat = rows_view(images, "images")
    severity = full_severity(context.severity, len(images))
    table = _noise_table(max(NOISE_TABLE, 2 * flat.shape[1]))
    _gaussian(flat, inside, context.stream, params.std, severity, table)


@lru_cache(maxsize=4)
def _noise_table(size: int) -> np.ndarray:
    """``size`` standard normal numbers, fixed: each image's noise is a window of it at a random offset (a noise
    texture), which costs a read per pixel instead of a normal draw; at least twice an image, so windows vary.
    Stored as int8 in units of 1 / :data:`NOISE_LEVELS`."""
    normal = np.random.default_rng(20240101).standard_normal(size) * NOISE_LEVELS
    return np.clip(np.round(normal), -127, 127).astype(np.int8)


@kernel(fastmath=True)
def _gaussian(
    flat: np.ndarray, inside: np.ndarray, stream: np.ndarray, std: float, severity: np.ndarray, table: np.ndarray
) -> None:
    size = flat.shape[1]
    for i in range(flat.shape[0]):
        if inside[i]:
            s = np.float32(std * severity[i] / NOISE_LEVELS)
            start = int(uniform(stream, i, 0.0, table.shape[0] - size))
            row, noise = flat[i], table[start : start + size]
            for j in range(size):  # fastmath lets this loop run in SIMD lanes (5x): the clamps keep it in range
                v = np.float32(row[j]) + s * noise[j] + np.float32(0.5)
                row[j] = np.uint8(min(max(v, np.float32(0.0)), np.float32(255.0)))


def random_erase(params: RandomErase, images: np.ndarray, inside: np.ndarray, context: Context) -> None:
    """One rectangle of ``fraction`` (x severity) of the area, with the image's aspect ratio, placed uniformly in
    each image inside, is set to ``value``: two uniform draws per row inside."""
    _, h, w, _ = images.shape
    lines = rows_view(images, "images").reshape(len(images), h, 3 * w)
    severity = full_severity(context.severity, len(images))
    _erase(lines, inside, context.stream, params.fraction, severity, params.value)


@kernel()
def _erase(
    lines: np.ndarray, inside: np.ndarray, stream: np.ndarray, fraction: float, severity: np.ndarray, value: int
) -> None:
    """``lines``: the images as (N, H, W * 3); the rectangle's sides are the image's times sqrt(fraction x
    severity), rounded, at least 1 pixel (none at severity 0)."""
    h, w = lines.shape[1], lines.shape[2] // 3
    for i in range(lines.shape[0]):
        if inside[i]:
            side = np.sqrt(fraction * severity[i])
            eh = 0 if side == 0 else min(h, max(1, round(h * side)))
            ew = 0 if side == 0 else min(w, max(1, round(w * side)))
            top = min(int(uniform(stream, i, 0.0, h - eh + 1.0)), h - eh)
            left = min(int(uniform(stream, i, 0.0, w - ew + 1.0)), w - ew)
            for y in range(top, top + eh):  # loops, not a slice assignment: numba makes them vector stores
                line = lines[i, y]
                for x in range(3 * left, 3 * (left + ew)):
                    line[x] = value


def brightness_contrast(params: BrightnessContrast, images: np.ndarray, inside: np.ndarray, context: Context) -> None:
    """``(x / 255 - 0.5) * contrast + 0.5 + brightness``, clipped to [0, 1] and back to 0..255 (rounded), for the
    rows inside; with a severity s, brightness x s and contrast 1 + (contrast - 1) x s."""
    s = full_severity(context.severity, len(images))
    contrast = 1.0 + (params.contrast - 1.0) * s
    offset = 255.0 * (0.5 - 0.5 * contrast + params.brightness * s) + 0.5  # + 0.5: rounding, by truncation
    _affine(rows_view(images, "images"), inside, contrast.astype(np.float32), offset.astype(np.float32))


@kernel(fastmath=True)
def _affine(flat: np.ndarray, inside: np.ndarray, scale: np.ndarray, offset: np.ndarray) -> None:
    for i in range(flat.shape[0]):
        if inside[i]:
            row, a, b = flat[i], scale[i], offset[i]
            for j in range(flat.shape[1]):  # arithmetic, not a lookup table, so that it runs in SIMD lanes
                v = np.float32(row[j]) * a + b
                row[j] = np.uint8(min(max(v, np.float32(0.0)), np.float32(255.0)))


def blur(params: Blur, images: np.ndarray, inside: np.ndarray, context: Context) -> None:
    """A separable Gaussian blur of ``sigma`` (x severity) pixels (kernel radius 3 sigma, edges repeated) on the
    rows inside."""
    sigmas = params.sigma * full_severity(context.severity, len(images))
    for sigma in np.unique(sigmas[inside]):  # one batch per sigma: a single one without a fall-off
        rows = inside & (sigmas == sigma)
        if sigma > 0:
            images[rows] = _blurred(images[rows], float(sigma))


def _blurred(images: np.ndarray, sigma: float) -> np.ndarray:
    radius = max(1, int(np.ceil(3.0 * sigma)))
    taps = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma) ** 2)
    taps /= taps.sum()
    x = images.astype(np.float32)
    for axis in (1, 2):
        x = _convolve(x, taps.astype(np.float32), axis, radius)
    return np.clip(np.floor(x + 0.5), 0, 255).astype(np.uint8)


def _convolve(x: np.ndarray, taps: np.ndarray, axis: int, radius: int) -> np.ndarray:
    pad = [(0, 0)] * x.ndim
    pad[axis] = (radius, radius)
    padded = np.pad(x, pad, mode="edge")
    n = x.shape[axis]
    acc = np.zeros_like(x)
    for k, tap in enumerate(taps):
        acc += tap * np.take(padded, np.arange(k, k + n), axis=axis)
    return acc


def jpeg(params: Jpeg, images: np.ndarray, inside: np.ndarray, context: Context) -> None:
    """Each image inside, encoded as JPEG by Pillow and decoded again: real compression artefacts. The quality
    is ``quality``, or with a severity s, 100 - (100 - quality) x s, rounded (rows at s = 0 are left alone)."""
    from PIL import Image

    s = full_severity(context.severity, len(images))
    qualities = np.maximum(1, np.round(100.0 - (100.0 - params.quality) * s)).astype(int)
    for i in np.flatnonzero(inside & (s > 0)):
        buffer = io.BytesIO()
        Image.fromarray(images[i]).save(buffer, format="JPEG", quality=int(qualities[i]))
        buffer.seek(0)
        images[i] = np.asarray(Image.open(buffer).convert("RGB"))
