"""The ``deniednav`` command: one entry point, subcommands that are plain typed functions.

Environment flags are generated from :class:`deniednav.envs.config.EnvConfig`, with each field's docstring as
its help, so the command line and the Python API cannot drift apart. One module per command (``render``,
``train``, ``evaluate`` and ``record``, ``report``, ``play``, ``run``) holds its parser and what it runs;
:mod:`deniednav.cli.main` puts them together and turns errors into one line and an exit status.
"""

from deniednav.cli.main import build_parser, describe_os_error, main

__all__ = ["build_parser", "describe_os_error", "main"]
