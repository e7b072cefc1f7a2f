"""Numba kernels equal the slow NumPy reference on small cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from common.sim import (
    BOUNDARY_INFLOW,
    BOUNDARY_NEUMANN,
    BOUNDARY_OUTFLOW,
    advance_filaments,
    concentration_at,
    generate_instance,
    interpolate_wind,
    polar_noise,
    wind_substep,
)
from tests.conftest import environment
from tests.sim import reference


@pytest.mark.parametrize("boundary", [BOUNDARY_INFLOW, BOUNDARY_NEUMANN, BOUNDARY_OUTFLOW])
def test_wind_substep_equals_reference(boundary: int) -> None:
    rng = np.random.default_rng(7)
    u = 1.0 + 0.6 * rng.standard_normal((6, 7))  # some reversed flow next to the edges
    v = 0.3 * rng.standard_normal((6, 7))
    out_u, out_v = np.empty_like(u), np.empty_like(v)
    wind_substep(u, v, out_u, out_v, 2.0, 8.0, 0.1, 1.0, 0.2, boundary)
    ref_u, ref_v = reference.wind_substep(u, v, 2.0, 8.0, 0.1, (1.0, 0.2),
                                          boundary != BOUNDARY_NEUMANN,
                                          boundary == BOUNDARY_OUTFLOW)
    np.testing.assert_allclose(out_u, ref_u, rtol=0, atol=1e-13)
    np.testing.assert_allclose(out_v, ref_v, rtol=0, atol=1e-13)
    assert not np.allclose(out_u, u)  # the step did change the field
    if boundary == BOUNDARY_OUTFLOW:  # some flow would enter: the edges differ from copies
        copy_u, copy_v = reference.wind_substep(u, v, 2.0, 8.0, 0.1, (1.0, 0.2), True)
        assert (out_u[:, -1] != copy_u[:, -1]).sum() >= 1
        assert (out_v[[0, -1], :] != copy_v[[0, -1], :]).sum() >= 2


def test_interpolation_equals_reference_and_hits_vertices() -> None:
    rng = np.random.default_rng(3)
    u, v = rng.standard_normal((5, 5)), rng.standard_normal((5, 5))
    for x, y in rng.uniform(-1, 41, (200, 2)):
        got = interpolate_wind(u, v, 10.0, x, y)
        np.testing.assert_allclose(got, reference.interpolate(u, v, 10.0, x, y), atol=1e-12)
    assert interpolate_wind(u, v, 10.0, 20.0, 30.0) == (u[3, 2], v[3, 2])


def test_filament_step_equals_reference() -> None:
    rng = np.random.default_rng(11)
    n = 40
    x, y = rng.uniform(0, 40, n), rng.uniform(0, 40, n)
    r2 = rng.uniform(1e-3, 1.0, n)
    u = 1.0 + 0.2 * rng.standard_normal((5, 5))
    v = 0.2 * rng.standard_normal((5, 5))
    noise = rng.standard_normal((n, 3))
    ref = reference.filament_step(x, y, r2, u, v, 10.0, 0.5, 0.02, 0.05, 0.075, noise)
    advance_filaments(x, y, r2, n, u, v, 10.0, 0.5, 0.02, 0.05, 0.075, noise)
    for got, want in zip((x, y, r2), ref, strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_polar_wind_noise_equals_reference() -> None:
    rng = np.random.default_rng(12)
    u = 1.0 + 0.2 * rng.standard_normal((6, 7))
    v = 0.2 * rng.standard_normal((6, 7))
    turn, dspeed = 0.075 * rng.standard_normal((6, 7)), 0.07 * rng.standard_normal((6, 7))
    want = reference.polar_noise(u, v, turn, dspeed)
    polar_noise(u, v, turn, dspeed)
    np.testing.assert_allclose(u, want[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, want[1], rtol=0, atol=1e-12)


def test_polar_noise_turns_the_stable_wind() -> None:
    """The stable environment's W_v = 0.001 m/s on u and v barely turns the wind (angle
    std 0.003 rad); the polar form adds N(0, 0.075 rad) to the direction each step, so the
    same environment meanders (0.10 rad): the reading matters."""
    comp = generate_instance(environment("stable"), 0).tape
    polar = generate_instance(environment("stable", **{"wind.noise": "polar"}), 0).tape

    def angle_std(tape):  # type: ignore[no-untyped-def]
        return float(np.arctan2(tape.wind_v, tape.wind_u)[:, 1:-1, 1:-1].std())

    assert angle_std(comp) < 0.01
    assert angle_std(polar) > 10 * angle_std(comp)


def test_concentration_equals_reference_within_cutoff() -> None:
    """Tape concentration vs the uncut sum: |error| ≤ n_filaments × cutoff."""
    cutoff = 1e-3
    inst = generate_instance(environment("meandering"), 5)
    tape = inst.tape
    rng = np.random.default_rng(0)
    checked = 0
    for frame in (0, 300, 1200):
        a, b = tape.offsets[frame], tape.offsets[frame + 1]
        fx, fy, fr = (arr[a:b].astype(np.float64) for arr in (tape.fil_x, tape.fil_y, tape.fil_r))
        q = tape.fil_peak[a:b].astype(np.float64) * math.sqrt(8 * math.pi**3) * fr**3
        near = np.stack([fx, fy], 1)[:10] + rng.normal(0, 0.5, (min(10, b - a), 2))
        points = np.concatenate([near, rng.uniform(0, 40, (20, 2))])
        for px, py in points:
            want = reference.concentration(fx, fy, fr, q, px, py)
            got = concentration_at(tape, frame, px, py)
            assert abs(got - want) <= (b - a) * cutoff + 1e-6 * want
            checked += want > 10.0
    assert checked > 5  # some points were inside the plume, above the detection threshold
