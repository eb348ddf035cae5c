#!/usr/bin/env bash
# Regenerates the vendored three.js bundle of the plan viewer (issue 15):
#   tasks/assets/three.bundle.min.js   three.js and its OrbitControls, one minified IIFE that
#                                      defines the global `THREE` (scripts/vendor-three/entry.js
#                                      says which parts)
#   tasks/assets/three.LICENSE         three.js's MIT licence, from the same package
# from the npm registry, with the versions pinned below. Needs node and npm and the network;
# the build does not: the bundle is committed and `tasks/src/view.rs` embeds it.
# To update three.js: change THREE_VERSION, run this script, check the viewer's browser test
# (cargo test -p tasks --test view), commit both files.
set -euo pipefail
THREE_VERSION=0.187.0
ESBUILD_VERSION=0.28.2
root="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
npm init -y >/dev/null
npm install --no-audit --no-fund --save-exact "three@$THREE_VERSION" "esbuild@$ESBUILD_VERSION" >/dev/null
cp "$root/scripts/vendor-three/entry.js" entry.js
./node_modules/.bin/esbuild entry.js --bundle --minify --format=iife --global-name=THREE \
  --target=es2020 --legal-comments=none --log-level=warning \
  --banner:js="/* three.js (npm three@$THREE_VERSION) and OrbitControls, bundled by esbuild@$ESBUILD_VERSION (scripts/vendor-three.sh). MIT licence: three.LICENSE. */" \
  --outfile=three.bundle.min.js
cp three.bundle.min.js "$root/tasks/assets/three.bundle.min.js"
cp node_modules/three/LICENSE "$root/tasks/assets/three.LICENSE"
echo "wrote tasks/assets/three.bundle.min.js ($(wc -c < three.bundle.min.js) bytes) and tasks/assets/three.LICENSE"
