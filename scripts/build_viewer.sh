#!/usr/bin/env bash
# Builds the browser viewer's script: three.js from npm bundled with esbuild into build/viewer/viewer.js
# (one file; `compacta view` serves it, so no network is needed at run time). Needs node and npm.
set -euo pipefail
cd "$(dirname "$0")/.."
web=py/compacta/viewer/web
out="${1:-build/viewer}"
command -v npm > /dev/null || { echo "build_viewer.sh: npm is not installed (apt-get install nodejs npm)"; exit 1; }
( cd "$web" && npm ci --no-audit --no-fund --loglevel=error )
mkdir -p "$out"
"$web/node_modules/.bin/esbuild" "$web/main.js" --bundle --minify --format=iife --target=es2020 \
  --outfile="$out/viewer.js" --log-level=warning
echo "built: $out/viewer.js"
