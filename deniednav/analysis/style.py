"""The look of every analysis figure: a colour-blind-safe palette, readable sizes, and SVG + PNG output.

Figure functions are wrapped in :func:`styled`, so the rc settings apply while their artists are created
(matplotlib reads most settings at creation time, not when the figure is saved) and nowhere else.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any, ParamSpec, TypeVar

import matplotlib

matplotlib.use("Agg")  # headless: analysis runs on servers and in CI

from cycler import cycler
from matplotlib.figure import Figure

OKABE_ITO = (
    "#0072B2",  # blue
    "#E69F00",  # orange
    "#009E73",  # bluish green
    "#CC79A7",  # reddish purple
    "#56B4E9",  # sky blue
    "#D55E00",  # vermillion
    "#F0E442",  # yellow
    "#000000",  # black
)
"""Okabe & Ito's palette, distinguishable under the common colour-vision deficiencies; series colours in order."""

OUTCOME_COLOURS = {"SUCCESS": "#009E73", "COLLISION": "#D55E00", "TIMEOUT": "#8C8C8C"}
"""Success bluish green, collision vermillion, timeout mid grey: apart in hue and in lightness."""

OUTCOME_NAMES = {"SUCCESS": "success", "COLLISION": "crash", "TIMEOUT": "timeout"}
"""How figures name the outcomes (the paper says "crash")."""

LINESTYLES = ("-", "--", ":", "-.")
"""Cycled after the palette runs out, so more than eight series stay apart."""

PNG_DPI = 150

RC: dict[Any, Any] = {  # Any keys: matplotlib types rc_context with a Literal of every rc name
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "legend.fontsize": 9,
    "figure.titlesize": 12,
    "axes.prop_cycle": cycler(color=OKABE_ITO),
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "legend.frameon": False,
    "svg.fonttype": "none",  # text stays text in the SVG: smaller, searchable
    "svg.hashsalt": "deniednav",  # stable element ids, so the same data gives the same SVG
}
"""The rc settings of every analysis figure."""

P = ParamSpec("P")
R = TypeVar("R")


def styled(func: Callable[P, R]) -> Callable[P, R]:
    """Run ``func`` with :data:`RC` applied (and restored afterwards)."""

    @functools.wraps(func)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        with matplotlib.rc_context(RC):
            return func(*args, **kwargs)

    return wrapper


def series_style(index: int) -> dict[str, str]:
    """Colour and line style of the ``index``-th series: the palette first, then the palette with other dashes."""
    return {
        "color": OKABE_ITO[index % len(OKABE_ITO)],
        "linestyle": LINESTYLES[(index // len(OKABE_ITO)) % len(LINESTYLES)],
    }


def new_figure(width: float, height: float) -> Figure:
    """A figure of ``width`` x ``height`` inches with constrained layout; call inside :func:`styled` code."""
    return Figure(figsize=(width, height), layout="constrained")


def save_figure(fig: Figure, stem: Path) -> list[Path]:
    """Write ``stem.svg`` and ``stem.png`` (150 dpi), creating parent folders; return the two paths.

    The SVG carries no date, so rewriting unchanged data gives an identical file.
    """
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    svg, png = stem.with_name(stem.name + ".svg"), stem.with_name(stem.name + ".png")
    with matplotlib.rc_context(RC):
        fig.savefig(svg, format="svg", metadata={"Date": None})
        fig.savefig(png, format="png", dpi=PNG_DPI)
    return [svg, png]


def side_label(side: float) -> str:
    """A zone side as the paper writes it: ``0x0``, ``3x3``, ``2.5x2.5``."""
    text = f"{float(side):g}"
    return f"{text}x{text}"
