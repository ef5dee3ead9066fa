"""The analysis figures, in one place. Each takes DataFrames (from :func:`~deniednav.analysis.results.load_results`)
and returns a :class:`matplotlib.figure.Figure`; :func:`~deniednav.analysis.style.save_figure` writes SVG + PNG.
"""

from __future__ import annotations

from deniednav.analysis.bars import success_bars
from deniednav.analysis.curves import lr_curves, training_curves
from deniednav.analysis.paths import path_panels, path_plot
from deniednav.analysis.style import save_figure

__all__ = ["lr_curves", "path_panels", "path_plot", "save_figure", "success_bars", "training_curves"]
