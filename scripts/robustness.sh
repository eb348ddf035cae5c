#!/usr/bin/env bash
# The robustness benchmark of issue 24 (README, "The robustness benchmark"): 50 variants of the
# shipped scenarios, seed 1, each planned with the default path under the default time limit
# of 180 s; writes out-robustness/robustness.json, robustness.csv, the variants and each run's
# output. It may take long (up to 50 x 180 s); it is not part of the test suite. Extra
# arguments go to `bimanual robustness` (e.g. --jobs 2, --timeout 60, --only toy-vehicle).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked -q -p tasks --bin bimanual
"${CARGO_TARGET_DIR:-target}/release/bimanual" robustness --variants 50 --seed 1 --out out-robustness "$@"
