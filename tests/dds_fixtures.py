"""What the DDS tests share: whether UDP on 127.0.0.1 works, and DDS domains of their own."""

from __future__ import annotations

import random
import socket

import pytest

_DOMAINS = iter(random.sample(range(1, 201), 200))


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
    """A DDS domain id no other test of this session used (1-200)."""
    return next(_DOMAINS)
