#!/usr/bin/env bash
# The project's test command: sets up what is missing, then runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/setup-browser.sh   # headless chromium for the plan viewer's browser tests
cargo test --workspace --locked "$@"
