"""Loopback ports for the live-stream tests: a free port, and waiting for a bind."""

from __future__ import annotations

import socket
import time


def free_port(kind: int = socket.SOCK_DGRAM) -> int:
    """A port of ``kind`` (UDP by default) that nothing holds on 127.0.0.1 now."""
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until_bound(port: int, proc, limit: float = 120.0) -> None:
    """Block until some process has bound the UDP ``port`` (our own bind then fails)."""
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline and proc.poll() is None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                return
        time.sleep(0.05)
    raise AssertionError(f"the command did not bind udp port {port}")
