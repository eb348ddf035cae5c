#!/usr/bin/env bash
# The project's main job: sets up what is missing, builds the planner in release mode, plans the
# paper's toy-vehicle task (scenarios/toy-vehicle.toml), prints its table and the human-likeness
# summary, writes out/plan.json and the plots, and checks the plan on its own.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release --locked -q -p tasks --bin bimanual
./target/release/bimanual plan scenarios/toy-vehicle.toml --out out "$@"
./target/release/bimanual check out/plan.json
