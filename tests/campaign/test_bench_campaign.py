"""`plumeforge bench campaign` on a tiny cell: its figures are there and in range."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from plumeforge.cli import build_app

pytestmark = pytest.mark.slow


def test_bench_campaign_prints_cell_minutes_and_pool_busy_fraction() -> None:
    result = CliRunner().invoke(build_app(), [
        "bench", "campaign", "--trials", "3", "--population", "20", "--generations", "2",
        "--concurrency", "2", "--json"])
    assert result.exit_code == 0, result.output
    figures = json.loads(result.output.strip().splitlines()[-1])
    assert figures["finished"] == figures["trials"] == 3
    assert 0 < figures["cell_minutes"] < 10
    assert 0 < figures["pool_busy_fraction"] <= 1
    assert figures["evaluations"] > 0 and figures["evaluations_per_s"] > 0
    assert 0.0 <= figures["median_success_rate"] <= 1.0
