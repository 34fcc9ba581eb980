#!/usr/bin/env bash
# The test command: set up if needed, then run the whole suite (unit + rclpy integration).
#   scripts/test.sh [pytest args...]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
# shellcheck disable=SC1091
source scripts/env.sh
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST   # tests never leave the machine
# compile the numba kernels up front, engine and node kernels at once (2 cores): under a minute on a
# fresh machine, a few seconds from the cache afterwards
python -m roleswitch_sim.tools.warmup --all
# three workers on two cores, each on its own ROS domain (tests/conftest.py): the graph tests
# wait on their nodes part of the time (docs/PERFORMANCE.md §6: -n 2, 3 and 4 side by side)
exec python -m pytest tests -n "${TEST_WORKERS:-3}" "$@"
