"""`plumeforge bench service` end to end on a short run (real pool, coordinator, workers),
and its refusal to report figures from a stack short of workers or a stalled dispatch.

Rates are wall-clock figures, so nothing here asserts their size; the test
checks that every figure is computed from runs that happened, and that the
summary keys are the medians of the listed runs.
"""

from __future__ import annotations

import statistics

import pytest

from plumeforge.cli._bench_service import (
    BenchError,
    _dispatch_rate,
    _wait_for_workers,
    bench_service,
    service_stack,
)


@pytest.mark.slow
def test_bench_service_reports_paired_rounds_and_their_medians() -> None:
    out = bench_service("quick", generations=2, rounds=2)  # the default's logic, smaller
    assert out["experiment"] == "quick" and out["population"] == 200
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


def test_no_figure_from_a_stack_short_of_workers_or_a_stalled_dispatch() -> None:
    # a real coordinator (SQLite file, Zenoh listener) that no worker process will join
    with service_stack(0) as coordinator:
        assert coordinator.worker_processes() == 0
        _wait_for_workers(coordinator, 0, timeout_s=0.0)  # asked for none: none is enough
        with pytest.raises(BenchError, match=r"^only 0 of 2 worker processes joined within "
                                             r"0\.3 s$"):
            _wait_for_workers(coordinator, 2, timeout_s=0.3)
        # no worker polls, so none of the 100 no-op evaluations is answered: no rate
        with pytest.raises(BenchError, match=r"^dispatch stalled: 100 of 100 no-op "
                                             r"evaluations unanswered after 0\.3 s$"):
            _dispatch_rate(coordinator, n_items=100, per_job=64, timeout_s=0.3)
        # the stalled jobs were withdrawn: a worker joining later would find none
        queue = coordinator.dispatcher.snapshot()
        assert (queue["pending"], queue["in_flight"]) == (0, 0)
