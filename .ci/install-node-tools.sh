#!/usr/bin/env bash
# Node packages installed locally into .node/ from the npm registry: the Khronos
# glTF validator (gltf-validator) that the tests use, and the widget HTML manager
# (@jupyter-widgets/html-manager) that standalone HTML exports inline so that they
# open without a kernel or a network. Skipped when npm is missing; what needs
# them then says how to get them.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
if [ -f "$root/.node/node_modules/gltf-validator/package.json" ] && \
   [ -f "$root/.node/node_modules/@jupyter-widgets/html-manager/package.json" ]; then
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
npm install --silent --no-audit --no-fund --prefix "$root/.node" gltf-validator@2.0.0-dev.3.10 @jupyter-widgets/html-manager@1.0.15 >/dev/null \
    || echo "npm install failed: the glTF validator tests and offline HTML export will be unavailable." >&2
exit 0
