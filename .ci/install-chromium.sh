#!/usr/bin/env bash
# The browser tests drive Debian's chromium (Playwright's own browser download
# does not work offline). Install it when it is missing and we are root;
# otherwise the browser tests skip and say how to get them.
set -uo pipefail
if command -v chromium >/dev/null 2>&1 || [ -x /usr/bin/chromium ]; then
    exit 0
fi
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
    echo "chromium is not installed and this is not root: the browser tests will be skipped." >&2
    echo "To run them: sudo apt-get install chromium   (then make test again)" >&2
    exit 0
fi
echo "Installing Debian's chromium for the browser tests..."
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq && apt-get install -y -qq chromium fonts-dejavu-core >/dev/null \
    || echo "Installing chromium failed: the browser tests will be skipped." >&2
exit 0
