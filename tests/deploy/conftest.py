"""Fixtures of the deployment tests."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.deploy.netns import Link, make_link


@pytest.fixture()
def link() -> Iterator[Link]:
    """A network namespace whose only way out is a veth to the host (tests/deploy/netns.py)."""
    with make_link() as made:
        yield made
