#!/usr/bin/env bash
# The browser tests drive Debian's chromium (Playwright's own browser download
# does not work offline), and the phone page's certificate is made with the
# openssl command. Installs them with apt-get when one is missing and we are
# root; exits non-zero when one is missing and cannot be installed, because the
# test command needs both.
set -euo pipefail
chromium=${WORKBENCH_CHROMIUM:-/usr/bin/chromium}  # where the browser tests look
if [ -x "$chromium" ] && command -v openssl >/dev/null 2>&1; then
    exit 0
fi
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
    echo "error: $chromium or openssl is missing and this is not root with apt-get: the browser tests need them." >&2
    echo "Install them (Debian: sudo apt-get install chromium fonts-dejavu-core openssl), then run this again." >&2
    exit 1
fi
echo "Installing Debian's chromium and openssl for the browser tests..."
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
if ! apt-get install -y -qq chromium fonts-dejavu-core openssl >/dev/null || [ ! -x "$chromium" ] \
        || ! command -v openssl >/dev/null 2>&1; then
    echo "error: installing chromium and openssl with apt-get failed: the browser tests cannot run." >&2
    exit 1
fi
