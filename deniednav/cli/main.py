"""deniednav: reinforcement-learning navigation when sensors are denied; train, evaluate, record, report.

:func:`build_parser` puts together the parser of every command (one module each); :func:`main` runs one and turns
its errors into one line on stderr and an exit status.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from deniednav.agents.dreamer.requirement import SheeprlMissing
from deniednav.cli.errors import describe_os_error, output_of
from deniednav.cli.evaluate import add_evaluate_parser, add_record_parser
from deniednav.cli.play import add_play_parser
from deniednav.cli.render import add_render_parser
from deniednav.cli.report import add_report_parser
from deniednav.cli.run import add_run_parser
from deniednav.cli.train import add_train_parser
from deniednav.viz.play import PlayUnavailable

__all__ = ["build_parser", "describe_os_error", "main"]

DESCRIPTION = __doc__.splitlines()[0].removeprefix("deniednav: ")
"""The first line of the ``deniednav --help`` page."""


def build_parser() -> argparse.ArgumentParser:
    """The parser of the ``deniednav`` command and its subcommands, in the order ``--help`` lists them."""
    from deniednav.version import __version__

    parser = argparse.ArgumentParser(prog="deniednav", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"deniednav {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    add_render_parser(sub)
    add_train_parser(sub)
    add_evaluate_parser(sub)
    add_record_parser(sub)
    add_report_parser(sub)
    add_run_parser(sub)
    add_play_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command. Its errors are one line on stderr, never a traceback, and return 2: a refused request (a bad
    value, a missing or existing file) and a failure of the operating system (permission, disk full, not a
    directory: what failed, the path and the system's reason). An interruption (Ctrl-C) says what was kept and
    returns 130."""
    parser = build_parser()
    ns = parser.parse_args(argv)
    try:
        code = ns.func(ns)
    except OSError as exc:  # deniednav's own FileNotFoundError / FileExistsError carry a message and no errno
        error = describe_os_error(exc, output_of(ns), getattr(ns, "interrupted", ""))
        print(f"deniednav {ns.command}: error: {error}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, SheeprlMissing, PlayUnavailable, ImportError) as exc:  # an extra not installed
        print(f"deniednav {ns.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        kept = getattr(ns, "interrupted", "what was written so far is kept")
        print(f"deniednav {ns.command}: interrupted; {kept}", file=sys.stderr)
        return 130
    return code if isinstance(code, int) else 0
