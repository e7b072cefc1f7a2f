"""A network namespace joined to the host by a veth pair, for worker-on-another-machine tests.

As root, :func:`make_link` makes a namespace and a veth pair with unique
names and puts two addresses of an unused private /30 on the two ends
(nothing else on the host is touched); a process started with
``ip netns exec NETNS`` can reach the host end only. Both are deleted on exit.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass

import pytest


@dataclass(frozen=True)
class Link:
    netns: str
    host_ip: str
    ns_ip: str


def ip(*args: str, netns: str | None = None, check: bool = True
       ) -> subprocess.CompletedProcess[str]:
    cmd = ["ip", *(["-n", netns] if netns else []), *args]
    return subprocess.run(cmd, check=check, capture_output=True, text=True, timeout=30)


def netns_unavailable() -> str | None:
    """Why a namespace cannot be made here, or None."""
    if sys.platform != "linux":
        return "network namespaces are Linux only"
    if os.geteuid() != 0:
        return "needs root to create a network namespace and a veth pair"
    if shutil.which("ip") is None:
        return "iproute2 (`ip`) is not installed"
    try:
        ip("netns", "list")
    except (subprocess.CalledProcessError, OSError) as err:
        return f"`ip netns` is unavailable: {err}"
    return None


def unused_subnet() -> str:
    """A /30 prefix `10.213.X` that no address or route on this host touches yet."""
    taken = ip("-o", "-4", "addr", "show").stdout + ip("-4", "route", "show", "table",
                                                        "all").stdout
    for _ in range(50):
        prefix = f"10.213.{secrets.randbelow(64) * 4}"
        if f"{prefix}." not in taken and "10.213.0.0/16" not in taken:
            return prefix
    pytest.skip("no free 10.213.X.0/30 on this host")


@contextlib.contextmanager
def make_link() -> Iterator[Link]:
    """A namespace and its veth pair (skips the test where that is impossible)."""
    reason = netns_unavailable()
    if reason:
        pytest.skip(reason)
    tag = secrets.token_hex(3)
    netns, host_end, ns_end = f"pf-test-{tag}", f"pf-{tag}-h", f"pf-{tag}-n"  # ≤ 15 chars
    prefix = unused_subnet()
    made = Link(netns, f"{prefix}.1", f"{prefix}.2")
    try:
        ip("netns", "add", netns)
        ip("link", "add", host_end, "type", "veth", "peer", "name", ns_end)
        ip("link", "set", ns_end, "netns", netns)
        ip("addr", "add", f"{made.host_ip}/30", "dev", host_end)
        ip("link", "set", host_end, "up")
        ip("addr", "add", f"{made.ns_ip}/30", "dev", ns_end, netns=netns)
        ip("link", "set", ns_end, "up", netns=netns)
        ip("link", "set", "lo", "up", netns=netns)
        yield made
    finally:
        ip("netns", "delete", netns, check=False)  # takes its veth end, and so the pair
        ip("link", "delete", host_end, check=False)  # if it never reached the namespace
    assert netns not in ip("netns", "list").stdout
    assert host_end not in ip("-o", "link", "show").stdout
