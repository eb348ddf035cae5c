#!/usr/bin/env bash
# Installs, when missing, the browser the plan viewer's tests run (tasks/tests/view.rs):
# Debian's `chromium`, driven headless. Run as root (or with sudo available). Idempotent.
# It fails loudly when chromium cannot be installed: the browser tests do not skip.
set -euo pipefail
if [ -n "${CHROMIUM:-}" ] || command -v chromium >/dev/null; then
  exit 0
fi
echo "setup-browser: installing chromium" >&2
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium >/dev/null
command -v chromium >/dev/null || { echo "setup-browser: chromium is still missing" >&2; exit 1; }
