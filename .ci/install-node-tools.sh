#!/usr/bin/env bash
# Node tools the tests use, installed locally into .node/ from the npm registry:
# the Khronos glTF validator (npm package gltf-validator). Skipped when npm is
# missing; the tests that need it then skip and say how to get it.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
if [ -f "$root/.node/node_modules/gltf-validator/package.json" ]; then
    exit 0
fi
if ! command -v npm >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq && apt-get install -y -qq nodejs npm >/dev/null || true
    fi
fi
if ! command -v npm >/dev/null 2>&1; then
    echo "npm is not installed: the glTF validator tests will be skipped (apt-get install npm)." >&2
    exit 0
fi
mkdir -p "$root/.node"
npm install --silent --no-audit --no-fund --prefix "$root/.node" gltf-validator@2.0.0-dev.3.10 >/dev/null \
    || echo "npm install gltf-validator failed: the glTF validator tests will be skipped." >&2
exit 0
