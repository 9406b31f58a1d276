#!/usr/bin/env bash
# Create the project's venv with the given Python; on Debian, where venv or pip
# may be a separate package, install it first when we are root.
set -euo pipefail
python=${1:-python3}
venv=${2:?venv path}
if [ -x "$venv/bin/python" ] && "$venv/bin/python" -m pip --version >/dev/null 2>&1; then
    exit 0
fi
if ! "$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
    echo "The workbench needs Python 3.11 or newer; $python is $("$python" --version 2>&1)." >&2
    exit 1
fi
rm -rf "$venv"
if ! "$python" -m venv "$venv" 2>/dev/null; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        ver=$("$python" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "python$ver-venv" || \
            DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv
        rm -rf "$venv"
        "$python" -m venv "$venv"
    else
        echo "Cannot create a venv: install your Python's venv package (Debian: sudo apt-get install python3-venv)." >&2
        exit 1
    fi
fi
"$venv/bin/python" -m pip install --disable-pip-version-check -q --upgrade pip
