#!/usr/bin/env bash
# Node packages from the committed package.json and package-lock.json, installed
# with `npm ci` into .node/: the Khronos glTF validator (gltf-validator) that
# checks the .glb exports, and the widget HTML manager
# (@jupyter-widgets/html-manager) that standalone HTML pages inline so that they
# open without a kernel or a network. As root, nodejs and npm come from apt-get
# when missing. Exits non-zero when they cannot be installed: the test command
# needs them (outside the tests, what needs them says how to get them).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
prefix="$root/.node"
if [ -f "$prefix/node_modules/gltf-validator/package.json" ] && \
   [ -f "$prefix/node_modules/@jupyter-widgets/html-manager/dist/embed-amd.js" ] && \
   cmp -s "$root/package-lock.json" "$prefix/package-lock.json" && command -v node >/dev/null 2>&1; then
    exit 0
fi
if ! command -v npm >/dev/null 2>&1 || ! command -v node >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "Installing Debian's nodejs and npm for the node tools..."
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq nodejs npm >/dev/null
    else
        echo "error: node and npm are needed for the glTF validator and the offline HTML export." >&2
        echo "Install them (Debian: sudo apt-get install nodejs npm), then run this again." >&2
        exit 1
    fi
fi
mkdir -p "$prefix"
cp "$root/package.json" "$root/package-lock.json" "$prefix/"
echo "Installing the node tools into $prefix (npm ci)..."
if ! npm ci --silent --ignore-scripts --no-audit --no-fund --prefix "$prefix"; then
    echo "error: npm ci failed in $prefix: the glTF validator and the offline HTML export are not installed." >&2
    exit 1
fi
for needed in gltf-validator/package.json @jupyter-widgets/html-manager/dist/embed-amd.js; do
    if [ ! -f "$prefix/node_modules/$needed" ]; then
        echo "error: npm ci finished but $prefix/node_modules/$needed is missing." >&2
        exit 1
    fi
done
