"""The command line as a user reads it: plain-language help in argument groups, closed sets as choices, the same
names across commands, ``--version`` and ``python -m deniednav``."""

import argparse
import dataclasses
import subprocess
import sys

import pytest

from deniednav.cli import build_parser, main
from deniednav.cli.flags import DENIAL_FIELDS, field_docs, plain_text
from deniednav.denial.registry import names
from deniednav.envs.config import MODALITIES, EnvConfig
from deniednav.evaluation.spec import EvalSpec
from deniednav.version import __version__

COMMANDS = ("render", "train", "evaluate", "record", "report", "run", "play")
MARKUP = ("``", ":mod:", ":class:", ":func:", ":meth:", ":data:", ":attr:")


def help_of(command, capsys):
    with pytest.raises(SystemExit) as stop:
        main([command, "--help"])
    assert stop.value.code == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("command", COMMANDS)
def test_help_is_plain_language(command, capsys):
    text = help_of(command, capsys)
    for markup in MARKUP:
        assert markup not in text, (command, markup)
    if command != "train":  # train's --preset help belongs to the training presets
        assert "SPEC" not in text


@pytest.mark.parametrize(
    ("command", "groups"),
    [
        ("render", ["output", "picture", "environment", "denial"]),
        ("play", ["driving", "environment", "denial"]),
        ("train", ["environment", "denial"]),
        ("evaluate", ["policy", "output", "evaluation"]),
        ("record", ["policy", "output", "evaluation"]),
        ("report", ["output", "figures"]),
        ("run", ["output", "execution"]),
    ],
)
def test_flags_sit_in_argument_groups(command, groups, capsys):
    text = help_of(command, capsys)
    for group in groups:
        assert f"\n{group}:\n" in text, (command, group)


def test_every_environment_flag_is_under_environment_or_denial():
    assert set(DENIAL_FIELDS) <= {f.name for f in dataclasses.fields(EnvConfig)}
    render = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)).choices["render"]
    titles = {a.dest: g.title for g in render._action_groups for a in g._group_actions}
    for f in dataclasses.fields(EnvConfig):
        dest = f"{f.name}_file" if f.name == "zones" else f.name
        assert titles[dest] == ("denial" if f.name in DENIAL_FIELDS else "environment"), f.name
    assert titles["profile"] == "environment" and titles["out"] == "output"


def test_docstrings_become_plain_text_with_flags_for_fields():
    assert plain_text("see :class:`~deniednav.denial.shapes.Zone` and :mod:`deniednav.cores`") == (
        "see Zone and deniednav.cores"
    )
    assert plain_text("``random``:   a new\n    goal") == "random: a new goal"
    docs = field_docs(EnvConfig)
    assert "--zone-center" in docs["zone_placement"] and "--goal-position" in docs["goal"]
    assert all(m not in doc for doc in [*docs.values(), *field_docs(EvalSpec).values()] for m in MARKUP)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["render", "--modality", "sonar"], "argument --modality: invalid choice: 'sonar'"),
        (["evaluate", "RUN", "--denied", "gps"], "argument --denied: invalid choice: 'gps'"),
        (["train", "--profile", "fast"], "argument --profile: invalid choice: 'fast'"),
        (["render", "--camera-effect", "glare"], "argument --camera-effect: invalid choice: 'glare' (choose from"),
        (["record", "RUN", "--format", "avi"], "argument --format: invalid choice: 'avi'"),
        (["render", "--lidar-effect", "dropout(probability=2)"], "argument --lidar-effect: lidar_effect="),
    ],
)
def test_closed_sets_refuse_other_values_with_argparse_s_message(argv, message, capsys):
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    assert message in capsys.readouterr().err


def test_closed_sets_show_their_choices_from_the_code(capsys):
    text = help_of("render", capsys)
    assert "{" + ",".join(MODALITIES) + "}" in text
    assert "Choices: " + ", ".join(names("camera")) in " ".join(text.split())
    assert "--denial-preset {fog,glass_walls,gnss_jamming,sun_glare}" in text


def test_evaluate_and_record_take_the_same_policy_flags(capsys):
    evaluate, record = help_of("evaluate", capsys), help_of("record", capsys)
    for flag in ("--model", "--modality", "--policy-id", "--device", "--trust-model", "--threads", "--zones"):
        assert flag in evaluate and flag in record, flag
    assert "--zone " not in record  # the deprecated name is not advertised


def test_the_former_record_zone_flag_warns_once_and_cannot_be_mixed(tmp_path, capsys):
    assert main(["record", str(tmp_path / "none"), "--zone", "3", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "--zone is deprecated; use --zones" in err and "no run directory" in err
    assert main(["record", str(tmp_path / "none"), "--zone", "3", "--zones", "3"]) == 2
    assert "give --zones only" in capsys.readouterr().err


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out == f"deniednav {__version__}\n"


def test_python_m_deniednav_version():
    run = subprocess.run([sys.executable, "-m", "deniednav", "--version"], capture_output=True, text=True)
    assert run.returncode == 0 and run.stdout == f"deniednav {__version__}\n", run.stderr
