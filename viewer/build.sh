#!/bin/sh
# Rebuild the replay viewer bundle that redundancy.outputs.replay inlines into replay.html.
# Needs node + npm (only for developers; users get the committed bundle).
#   sh viewer/build.sh
set -eu
cd "$(dirname "$0")"
VENDOR=../src/redundancy/outputs/vendor

# Exact versions come from package.json / package-lock.json.
if [ ! -d node_modules/three ] || [ ! -d node_modules/esbuild ]; then
  npm ci --no-audit --no-fund
fi

mkdir -p "$VENDOR"
# One minified IIFE (app + three + OrbitControls); license comments kept at the end.
./node_modules/.bin/esbuild src/replay.js \
  --bundle --minify --format=iife --target=es2020 \
  --legal-comments=eof \
  --outfile="$VENDOR/replay.bundle.js"
cp node_modules/three/LICENSE "$VENDOR/three.LICENSE"
echo "built $VENDOR/replay.bundle.js ($(wc -c < "$VENDOR/replay.bundle.js") bytes)"
