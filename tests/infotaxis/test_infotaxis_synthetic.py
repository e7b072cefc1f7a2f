"""Sanity of the method: Infotaxis in a world whose hits come from its own model.

True model Df = 1 m²/s, R = 10 /s, τ = 100 s (a = 0.1 m, V = 0.5 m/s): a
broad plume. With the true parameters ≥ 90 % of 100 searches must find the
source within 600 s; with parameters 30× too diffusive, or a plume 10× too
narrow (Df/10, 10 R, τ/10), the success rate must drop by at least 30 points. Printed by
`bench/infotaxis.py --synthetic` too (docs/infotaxis.md).
"""

from __future__ import annotations

from common.infotaxis import PlumeModel, synthetic_searches

TRUE = PlumeModel(1.0, 10.0, 100.0)


def test_true_parameters_find_the_source() -> None:
    res = synthetic_searches(TRUE, TRUE, searches=100, seed=0)
    assert res.searches == 100
    assert res.success_rate >= 0.9
    assert res.median_time_s is not None and res.median_time_s < 400.0


def test_wrong_parameters_do_measurably_worse() -> None:
    good = synthetic_searches(TRUE, TRUE, searches=100, seed=0).success_rate
    narrow = TRUE._replace(df_m2ps=0.1, rate_hz=100.0, tau_s=10.0)
    for wrong in (TRUE._replace(df_m2ps=30.0), narrow):
        bad = synthetic_searches(TRUE, wrong, searches=100, seed=0).success_rate
        assert bad <= good - 0.3, wrong


def test_same_seed_same_searches() -> None:
    a = synthetic_searches(TRUE, TRUE, searches=10, seed=5)
    b = synthetic_searches(TRUE, TRUE, searches=10, seed=5)
    assert a.times_s == b.times_s
