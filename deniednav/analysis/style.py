"""The look of every analysis figure: a colour-blind-safe palette, readable sizes, and SVG + PNG output.

Figure functions are wrapped in :func:`styled`, so the rc settings apply while their artists are created
(matplotlib reads most settings at creation time, not when the figure is saved) and nowhere else.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Mapping, Sequence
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

POLICY_PALETTE = (
    *OKABE_ITO[:6],
    "#882255",  # wine
    "#44AA99",  # teal
    "#999933",  # olive
    "#332288",  # indigo
    "#AA4499",  # purple
    "#DDCC77",  # sand
    "#661100",  # brown
    "#000000",  # black
)
"""The page-wide policy colours: Okabe & Ito's first six, then Paul Tol's muted scheme and black (yellow left
out: it vanishes on white). Past its 14 colours, :func:`policy_style` varies hatches, dashes and markers."""

HATCHES = (None, "...", "xx", "\\\\")
"""Bar hatches of the palette's first, second, ... round (a seed group's mean is hatched ``///`` on top)."""

MARKERS = ("o", "s", "^", "D")
"""Line markers of the palette's first, second, ... round."""

LEGEND_WRAP = 28
"""Legend labels longer than this many characters are wrapped at ``-``, ``_`` or spaces."""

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


def policy_colors(ids: Sequence[str]) -> dict[str, str]:
    """One colour per policy id (or seed-group mean) for the whole report: :data:`POLICY_PALETTE` in the order of
    the sorted distinct ids, cycling past its end (:func:`policy_style` tells those apart by hatch and marker).

    The same ids give the same colours whatever their order, so every figure of a page agrees.
    """
    unique = sorted({str(i) for i in ids})
    return {p: POLICY_PALETTE[k % len(POLICY_PALETTE)] for k, p in enumerate(unique)}


def policy_style(policy_id: str, colors: Mapping[str, str] | None, fallback: int) -> dict[str, str | None]:
    """Colour, line style, hatch and marker of a policy's series: from the page-wide ``colors``
    (:func:`policy_colors`) when it names the policy, with the palette round (its position in ``colors`` over the
    palette's length) choosing dashes, hatch and marker; else the ``fallback``-th of the figure's own order."""
    if colors is not None and policy_id in colors:
        index = list(colors).index(policy_id)
        color = colors[policy_id]
    else:
        index, color = fallback, POLICY_PALETTE[fallback % len(POLICY_PALETTE)]
    round_ = index // len(POLICY_PALETTE)
    return {
        "color": color,
        "linestyle": LINESTYLES[round_ % len(LINESTYLES)],
        "hatch": HATCHES[round_ % len(HATCHES)],
        "marker": MARKERS[round_ % len(MARKERS)],
    }


def wrap_label(text: str, width: int = LEGEND_WRAP) -> str:
    """A legend label broken into lines of at most about ``width`` characters, after ``-``, ``_``, ``,`` or a
    space (a suite's policy ids, ``ppo-lidar-l3-s2-cur50000-o...``, have no spaces); a part longer than ``width``
    with no break is cut into ``width``-character pieces."""
    parts = [p for p in re.split(r"(?<=[-_, ])(?<!\de-)", str(text)) if p]
    lines, line = [], ""
    for part in parts:
        while len(part) > width:
            if line:
                lines.append(line)
                line = ""
            lines.append(part[:width])
            part = part[width:]
        if line and len(line) + len(part.rstrip()) > width:
            lines.append(line)
            line = ""
        line += part
    if line:
        lines.append(line)
    return "\n".join(s.rstrip() for s in lines)


def new_figure(width: float, height: float) -> Figure:
    """A figure of ``width`` x ``height`` inches with constrained layout; call inside :func:`styled` code."""
    return Figure(figsize=(width, height), layout="constrained")


SAVE_PAD = 0.08
"""Inches of margin around the tight bounding box of a saved figure."""


def save_figure(fig: Figure, stem: Path) -> list[Path]:
    """Write ``stem.svg`` and ``stem.png`` (150 dpi), creating parent folders; return the two paths.

    Both are cropped or grown to the tight bounding box of every artist (``bbox_inches="tight"``), so a legend
    or label outside the axes is never cut off. The SVG carries no date, so rewriting unchanged data gives an
    identical file.
    """
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    svg, png = stem.with_name(stem.name + ".svg"), stem.with_name(stem.name + ".png")
    with matplotlib.rc_context(RC):
        tight: dict[str, Any] = {"bbox_inches": "tight", "pad_inches": SAVE_PAD}
        fig.savefig(svg, format="svg", metadata={"Date": None}, **tight)
        fig.savefig(png, format="png", dpi=PNG_DPI, **tight)
    return [svg, png]


CLEAN = "clean"
"""How a zone side of 0 (no zone) is written."""


def side_label(side: float) -> str:
    """A zone side as the paper writes it, ``3x3``, ``2.5x2.5``; no zone (side 0) is ``clean``."""
    if float(side) == 0:
        return CLEAN
    text = f"{float(side):g}"
    return f"{text}x{text}"


def zone_text(side: float) -> str:
    """A zone side in a sentence: ``3x3 m``, or ``clean`` for no zone."""
    return CLEAN if float(side) == 0 else f"{side_label(side)} m"
