#!/usr/bin/env bash
# Set up and run the tests: install deniednav with its dev tools, lint, check the formatting, type-check, test.
set -euo pipefail
cd "$(dirname "$0")/.."
export OMP_WAIT_POLICY=passive
python -m pip install --quiet --disable-pip-version-check -e ".[dev]"
ruff check deniednav tests benchmarks
ruff format --check deniednav tests benchmarks
mypy
python -m pytest -q tests
