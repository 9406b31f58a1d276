#!/usr/bin/env bash
# The browser tests drive Debian's chromium (Playwright's own browser download
# does not work offline). Installs it with apt-get when it is missing and we are
# root; exits non-zero when it is missing and cannot be installed, because the
# test command needs it.
set -euo pipefail
chromium=${WORKBENCH_CHROMIUM:-/usr/bin/chromium}  # where the browser tests look
if [ -x "$chromium" ]; then
    exit 0
fi
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
    echo "error: $chromium is missing and this is not root with apt-get: the browser tests need it." >&2
    echo "Install it (Debian: sudo apt-get install chromium fonts-dejavu-core), then run this again." >&2
    exit 1
fi
echo "Installing Debian's chromium for the browser tests..."
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
if ! apt-get install -y -qq chromium fonts-dejavu-core >/dev/null || [ ! -x "$chromium" ]; then
    echo "error: installing chromium with apt-get failed: the browser tests cannot run." >&2
    exit 1
fi
