"""`plumeforge bench service` end to end on a short run (real pool, coordinator, workers).

Rates are wall-clock figures, so nothing here asserts their size; the test
checks that every figure is computed from runs that happened, and that the
summary keys are the medians of the listed runs.
"""

from __future__ import annotations

import statistics

import pytest

from services._bench import bench_service

pytestmark = pytest.mark.slow


def test_bench_service_reports_paired_rounds_and_their_medians() -> None:
    out = bench_service(generations=3, rounds=2)
    assert out["experiment"] == "g1_stable_corner" and out["population"] == 500
    local, service = out["local_runs_evals_per_s"], out["service_runs_evals_per_s"]
    assert len(local) == len(service) == len(out["round_ratios"]) == 2
    assert all(x > 0 for x in local + service)
    for ratio, lo, sv in zip(out["round_ratios"], local, service, strict=True):
        assert ratio == pytest.approx(sv / lo, abs=2e-3)
    assert out["service_efficiency"] == pytest.approx(statistics.median(out["round_ratios"]),
                                                      abs=2e-3)
    assert out["local_evals_per_s"] == pytest.approx(statistics.median(local), abs=0.1)
    assert out["service_efficiency_of_medians"] == pytest.approx(
        statistics.median(service) / statistics.median(local), abs=2e-3)
    assert out["dispatch_evals_per_s"] > 0
