"""``deniednav report``: one HTML page (and a Markdown twin) of every evaluation under a directory."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from deniednav.cli.flags import argument_group

OUT_HELP = (
    "the HTML page to write (default: report.html, STORE/report.html for a store); the Markdown twin and a "
    "<name>_figures/ folder of SVG and PNG files go beside it; files of those names that no earlier report wrote "
    "are refused"
)


def _report_command(ns: argparse.Namespace) -> None:
    from deniednav.analysis.report import write_report
    from deniednav.analysis.store_report import is_store, write_store_report

    if is_store(ns.results_dir):  # a suite's store: its current evaluations, with its studies
        html, md = write_store_report(ns.results_dir, ns.out, window=ns.window, progress=not ns.no_progress)
    else:
        out = Path(ns.out or "report.html")
        html, md = write_report(Path(ns.results_dir), out, window=ns.window, progress=not ns.no_progress)
    print(f"wrote {html} and {md}")


def add_report_parser(sub: Any) -> None:
    p = sub.add_parser(
        "report",
        help="one HTML page (and a Markdown twin) of every evaluation under a directory",
        description="Tables and figures of every results directory under RESULTS_DIR, grouped "
        "like the paper's studies, with the configs that produced them.",
    )
    p.add_argument("results_dir", help="a results directory, a folder holding several, or a suite's store")
    g = argument_group(p, "output")
    g.add_argument("--out", help=OUT_HELP)
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    argument_group(p, "figures").add_argument(
        "--window",
        type=int,
        default=100,
        help="training episodes in the rolling mean of the training curves (default: 100)",
    )
    p.set_defaults(func=_report_command)
