"""The Infotaxis kernels equal the NumPy reference on small grids.

Tolerances: the update agrees to 1e-12 relative per cell (same products,
other order); the expected entropy reductions to 1e-10 absolute (the
kernel's closed form vs summing every hypothetical posterior).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from common.infotaxis import (
    MOVES,
    PlumeModel,
    bayes_update,
    build_tables,
    choose_move,
    detection_rate,
    expected_entropy_terms,
    model_vector,
)
from tests.infotaxis import reference as ref

CASES = [  # (ny, nx, cell, wind (u, v), (Df, R, tau, a), dt)
    (5, 7, 1.0, (0.5, 0.0), (1.0, 10.0, 100.0, 0.1), 0.5),
    (6, 4, 0.5, (0.3, -0.4), (0.283, 91.15, 3.83, 0.1), 2.0),
    (8, 9, 2.0, (-1.2, 0.7), (0.05, 3.0, 500.0, 0.08), 1.0),
    (3, 3, 1.0, (0.0, 0.0), (2.0, 50.0, 10.0, 0.1), 0.5),
]


def _tables(ny: int, nx: int, cell: float, wind: tuple[float, float],
            model: tuple[float, float, float, float], dt: float) -> np.ndarray:
    df, rate, tau, a = model
    params = model_vector(PlumeModel(df, rate, tau, a, cell), dt)
    speed = math.hypot(*wind)
    wx, wy = (wind[0] / speed, wind[1] / speed) if speed > 1e-9 else (1.0, 0.0)
    tables = np.zeros((3, 2 * ny - 1, 2 * nx - 1))
    build_tables(params, wx, wy, speed, tables)
    return tables


def _posterior(ny: int, nx: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).dirichlet(np.full(ny * nx, 0.7)).reshape(ny, nx)


@pytest.mark.parametrize("case", CASES)
def test_bayes_update_equals_reference(case: tuple) -> None:
    ny, nx, cell, wind, model, dt = case
    tables = _tables(ny, nx, cell, wind, model, dt)
    rng = np.random.default_rng(1)
    post = _posterior(ny, nx, 2)
    expected = post.copy()
    for _ in range(12):
        ci, cj, hit = int(rng.integers(nx)), int(rng.integers(ny)), bool(rng.random() < 0.4)
        not_found = float(rng.choice([0.0, 0.215, 1.0]))
        assert bayes_update(post, tables, ci, cj, hit, not_found)
        expected = ref.update(expected, cell, ci, cj, hit, dt, wind, model, not_found)
        np.testing.assert_allclose(post, expected, rtol=1e-12, atol=1e-300)
    assert post.sum() == pytest.approx(1.0, abs=ny * nx * 1e-12)  # floor: 1e-12 per cell


@pytest.mark.parametrize("case", CASES)
def test_entropy_gain_and_choice_equal_reference(case: tuple) -> None:
    ny, nx, cell, wind, model, dt = case
    tables = _tables(ny, nx, cell, wind, model, dt)
    for seed in range(6):
        post = _posterior(ny, nx, 10 + seed)
        s = ref.entropy(post)
        rng = np.random.default_rng(seed)
        ci, cj = int(rng.integers(nx)), int(rng.integers(ny))
        want = ref.gains(post, cell, ci, cj, dt, wind, model)
        for m, (di, dj) in enumerate(MOVES):
            ti, tj = ci + int(di), cj + int(dj)
            if want[m] is None:
                continue
            got = -expected_entropy_terms(post, tables, ti, tj)  # = S − E(t)
            assert got == pytest.approx(want[m], abs=1e-10), (seed, m)
            assert want[m] >= -1e-12  # information never hurts in expectation
            assert s - want[m] >= -1e-12
        assert choose_move(post, tables, ci, cj) == ref.choose(post, cell, ci, cj, dt, wind,
                                                               model)


def test_rate_is_eq_2_21_and_extends_downwind() -> None:
    df, rate, tau, a, speed = 0.5, 20.0, 50.0, 0.1, 0.8
    lam = math.sqrt(df * tau / (1 + speed**2 * tau / (4 * df)))
    d = 3.0  # 3 m straight downwind (+x wind)
    want = a * rate / d * math.exp(-d / lam) * math.exp(d * speed / (2 * df))
    assert detection_rate(d, 0.0, 1.0, 0.0, speed, df, rate, tau, a, 0.5) == \
        pytest.approx(want, rel=1e-13)
    down = detection_rate(d, 0.0, 1.0, 0.0, speed, df, rate, tau, a, 0.5)
    up = detection_rate(-d, 0.0, 1.0, 0.0, speed, df, rate, tau, a, 0.5)
    side = detection_rate(0.0, d, 1.0, 0.0, speed, df, rate, tau, a, 0.5)
    assert down > side > up > 0
    # the rate at the source is clamped at half a cell, not infinite
    assert detection_rate(0.0, 0.0, 1.0, 0.0, speed, df, rate, tau, a, 0.5) == \
        pytest.approx(a * rate / 0.5 * math.exp(-0.5 / lam), rel=1e-13)


def test_extreme_parameters_stay_finite() -> None:
    """Df = 0.01 m²/s with V = 1.5 m/s: exp(s·V/2Df) alone would overflow at s = 40 m."""
    tables = _tables(40, 40, 1.0, (1.5, 0.0), (0.01, 500.0, 1000.0, 0.1), 2.0)
    assert np.isfinite(tables).all()
    assert tables[0].min() >= 0.0 and tables[0].max() <= 1.0
    np.testing.assert_allclose(tables[0] + tables[1], 1.0, atol=1e-15)


def test_impossible_outcome_leaves_map_unchanged() -> None:
    tables = _tables(4, 4, 1.0, (0.5, 0.0), (1.0, 1e-305, 1.0, 0.1), 0.5)
    post = _posterior(4, 4, 3)
    before = post.copy()
    assert not bayes_update(post, tables, 0, 0, True, 0.2)
    np.testing.assert_array_equal(post, before)
