#!/usr/bin/env bash
# Set up and run the main job: render the environment, run the speed benchmark, train PPO on the Lidar task
# with the cpu preset, evaluate it with the protocol (4 zone sizes x 5 repeats x 100 episodes), check the
# DreamerV3 pipeline (sheeprl) with its smoke preset (a pipeline check, not a result), write the report and a GIF
# of three episodes. Everything it writes goes to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
export OMP_WAIT_POLICY=passive
python -m pip install --quiet --disable-pip-version-check -e ".[dreamer]"
mkdir -p out
deniednav render --out out/td3.png --seed 0 --steps 2 --lidar-zone 3 --camera-zone 5
deniednav render --out out/empty.png --map empty --goal static --camera-zone 3 --zone-placement static \
  --spawn-pose -3.0 1.5 -0.46
python benchmarks/bench_env.py --quick --json out/bench_env.json
deniednav train --algo ppo --modality lidar --preset cpu --steps 300000 --seed 0 --eval-every 100000 \
  --eval-episodes 100 --threads 1 --force --out out/runs/ppo-lidar
deniednav evaluate out/runs/ppo-lidar --zones 0 3 5 7 --episodes 100 --repeats 5 --threads 1 --force \
  --out out/results/ppo-lidar
deniednav train --algo dreamerv3 --modality camera --preset smoke --steps 1000 --eval-every 500 --eval-episodes 10 \
  --checkpoint-every 500 --threads 1 --force --out out/runs/dreamerv3-smoke
deniednav evaluate out/runs/dreamerv3-smoke --zones 0 3 --episodes 20 --repeats 2 --threads 1 --force \
  --out out/results/dreamerv3-smoke
deniednav report out/results --out out/report.html
deniednav record out/runs/ppo-lidar --episodes 3 --zone 3 --out out/episodes.gif
echo "main job done: pictures out/td3.png and out/empty.png, speeds out/bench_env.json, runs out/runs/ppo-lidar"
echo "and out/runs/dreamerv3-smoke, records out/results/, report out/report.html (and out/report.md), episodes"
echo "out/episodes.gif"
