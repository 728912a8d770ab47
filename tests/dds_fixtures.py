"""What the DDS tests share: whether UDP on 127.0.0.1 works, and DDS domains of their own."""

from __future__ import annotations

import os
import random
import socket

import pytest


def _domains() -> list[int]:
    """Domains 1-200 in a random order; under pytest-xdist, only this worker's share of them
    (worker k of n takes the ids equal to k modulo n), so parallel workers never meet."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw")
    count = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    index = int(worker) if worker.isdigit() else 0
    mine = [d for d in range(1, 201) if d % count == index % count]
    return random.sample(mine, len(mine))


_DOMAINS = iter(_domains())


def loopback_udp_works() -> bool:
    """UDP over 127.0.0.1 works (DDS discovery and data over the loopback interface need it)."""
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
            rx.bind(("127.0.0.1", 0))
            rx.settimeout(1.0)
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
                tx.sendto(b"ping", rx.getsockname())
            return rx.recv(16) == b"ping"
    except OSError:
        return False


def need_loopback_dds() -> None:
    """Skip the test when UDP on 127.0.0.1 is unavailable."""
    if not loopback_udp_works():
        pytest.skip("UDP over 127.0.0.1 is unavailable, so DDS cannot run here")


def fresh_domain() -> int:
    """A DDS domain id no other test of this session (or xdist worker) used (1-200)."""
    return next(_DOMAINS)
