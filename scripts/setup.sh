#!/usr/bin/env bash
# Installs, when missing, what the project needs on a Debian machine: the Ipopt and NLopt
# libraries (Debian's packages, found with pkg-config by backends/build.rs) and pkg-config.
# Run as root (or with sudo available). Idempotent: does nothing when everything is present.
set -euo pipefail
need=()
for pkg in coinor-libipopt-dev libnlopt-dev pkg-config; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
  echo "setup: installing ${need[*]}" >&2
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi
command -v cargo >/dev/null || { echo "setup: cargo not found: install Rust (rustup) first" >&2; exit 1; }
