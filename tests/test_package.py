"""The top-level package: the Python API beside the CLI, and a light import."""

import subprocess
import sys

import deniednav
from deniednav.training import train as train_module


def test_train_api_is_the_function_the_cli_calls():
    assert deniednav.train is train_module.train
    assert deniednav.make_train_config("ppo", steps=10).algo == "ppo"


def test_import_does_not_load_torch():
    code = "import sys, deniednav; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_evaluation_api_is_the_function_the_cli_calls():
    from deniednav.evaluation.spec import EvalSpec
    from deniednav.training import evaluate as evaluate_module

    assert deniednav.evaluate is evaluate_module.evaluate and deniednav.record is evaluate_module.record
    assert deniednav.EvalSpec is EvalSpec


def test_the_command_runs_as_a_module_and_from_its_entry_point():
    import importlib
    import tomllib
    from pathlib import Path

    from deniednav.cli import main

    scripts = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())["project"]["scripts"]
    module, _, name = scripts["deniednav"].partition(":")
    assert getattr(importlib.import_module(module), name) is main
    for package in ("deniednav", "deniednav.cli"):
        run = subprocess.run([sys.executable, "-m", package, "--help"], capture_output=True, text=True)
        assert run.returncode == 0 and run.stdout.startswith("usage: deniednav "), run.stderr


def test_version_matches_pyproject():
    import tomllib
    from pathlib import Path

    from deniednav.version import __version__

    pyproject = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert deniednav.__version__ == __version__ == pyproject["project"]["version"]
