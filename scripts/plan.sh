#!/usr/bin/env bash
# The project's main job: sets up what is missing, builds the planner in release mode and plans
# the toy-vehicle task (for now: movement 1, P1a and P1b), printing its table.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo run --release --locked -q -p tasks --bin bimanual -- movement1 "$@"
