#!/usr/bin/env bash
# Set up and run the main job: the paper's whole benchmark (every study of SPEC 7, 85 jobs: train, evaluate with
# the protocol, report) at the smoke budget, a check of the pipeline end to end rather than a result. Everything
# it writes goes to out/paper-smoke/; the report is out/paper-smoke/report.html. Run it again to resume.
set -euo pipefail
cd "$(dirname "$0")/.."
export OMP_WAIT_POLICY=passive
python -m pip install --quiet --disable-pip-version-check -e ".[dreamer]"
deniednav run paper --budget smoke --store out/paper-smoke
