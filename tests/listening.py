"""Which TCP ports a process listens on, read from its own socket table (Linux)."""

from __future__ import annotations

import os


def listening_ports() -> set[int]:
    """TCP ports this process listens on: its socket inodes found in /proc/net/tcp{,6}
    in state LISTEN (0A). Self-contained (``os`` only): the browser tests send its
    source to a kernel to ask the kernel's own process."""
    inodes = set()
    for fd in os.listdir("/proc/self/fd"):
        try:
            target = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    ports = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = open(table).read().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:
                ports.add(int(fields[1].rsplit(":", 1)[1], 16))
    return ports
