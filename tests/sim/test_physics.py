"""Physics laws of the simulator, checked with numbers."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from common.sim import (
    PUFF_NORM,
    concentration_at,
    generate_instance,
    grid_shape,
    plume_maps,
    sensor_output,
    sensor_update,
    stable_substeps,
    wind_substep,
)
from tests.conftest import environment

CALM = {"wind.turbulence_std_mps": 0.0, "filaments.random_motion_frac": 0.0}


def test_filament_radius_follows_r2_r0_gamma_t() -> None:
    """In a uniform noiseless wind, a filament's age is its distance / Ws: R² = R0² + γ·age."""
    config = environment("stable", **CALM)
    inst = generate_instance(config, 3)
    tape = inst.tape
    xs = tape.sources[0, 0]
    a, b = tape.offsets[100], tape.offsets[101]
    x = tape.fil_x[a:b].astype(np.float64)
    r = tape.fil_r[a:b].astype(np.float64)
    age = (x - xs) / config.wind.speed_mps  # emitted at the source at the end of a step
    f = config.filaments
    expected = np.sqrt(f.initial_radius_m**2 + f.growth_rate_m2ps * age)
    assert b - a > 40
    np.testing.assert_allclose(r, expected, rtol=1e-5)
    np.testing.assert_allclose(tape.fil_y[a:b], tape.sources[0, 1], atol=1e-5)


def test_lone_filament_peak_is_q_over_sqrt8pi3_r3() -> None:
    """One filament (the first of a 0.001 Hz source) peaks at Q/(√(8π³)R³), Q in ng."""
    config = environment("stable", **CALM, **{"sources.0.filament_rate_hz": 0.001,
                                            "warmup_s": 0.0})
    inst = generate_instance(config, 1)
    tape = inst.tape
    frame = 20
    k = tape.offsets[frame]
    assert tape.offsets[frame + 1] - k == 1
    q_ng = 2.47 * 1e6 / 0.001
    r = math.sqrt(0.0316**2 + 0.02 * (frame - 1) * 0.5)  # emitted at the end of step 0
    peak = q_ng / (math.sqrt(8 * math.pi**3) * r**3)
    assert pytest.approx(math.sqrt(8 * math.pi**3)) == PUFF_NORM
    got = concentration_at(tape, frame, float(tape.fil_x[k]), float(tape.fil_y[k]))
    assert got == pytest.approx(peak, rel=1e-5)
    # one radius away the Gaussian is e^(-1/2) of the peak
    off = concentration_at(tape, frame, float(tape.fil_x[k]), float(tape.fil_y[k]) + r)
    assert off == pytest.approx(peak * math.exp(-0.5), rel=1e-4)


def test_sensor_step_response_and_thresholds() -> None:
    alpha, dt_, st = 0.5, 10.0, 500.0
    state, outs = 0.0, []
    for t in range(8):  # a step of 100 ng/m³ at t = 0
        state = sensor_update(state, 100.0, alpha)
        assert state == pytest.approx(100.0 * (1 - (1 - alpha) ** (t + 1)))
        outs.append(sensor_output(state, dt_, st))
    assert outs[0] == 50.0 and outs[-1] == pytest.approx(100.0 * (1 - 0.5**8))
    assert sensor_output(9.99, dt_, st) == 0.0
    assert sensor_output(10.0, dt_, st) == 10.0
    assert sensor_output(499.0, dt_, st) == 499.0
    assert sensor_output(2000.0, dt_, st) == 500.0


def test_uniform_wind_without_noise_stays_uniform() -> None:
    for name in ("stable", "meandering"):
        config = environment(name, **{"wind.turbulence_std_mps": 0.0})
        tape = generate_instance(config, 2).tape
        assert np.all(tape.wind_u == np.float32(config.wind.speed_mps))
        assert np.all(tape.wind_v == 0.0)


def test_turbulent_wind_keeps_its_mean_with_inflow_boundary() -> None:
    config = environment("meandering")
    tape = generate_instance(config, 4).tape
    mean_u = tape.wind_u.mean(axis=(1, 2))
    assert tape.wind_u.std() > 0.05  # it does meander
    assert abs(mean_u.mean() - 1.5) < 0.15
    assert np.all(mean_u > 0.5)  # never reverses on average


def test_one_substep_would_be_unstable_for_the_stable_environment() -> None:
    """κΔt/Δg² = 0.255 > 1/4: one Euler step per 0.5 s blows up; our sub-steps do not."""
    ny, nx = grid_shape(40, 40, 2.8)
    n_sub = stable_substeps(0.5, 2.8, 8.0, 0.5)
    assert n_sub >= 2

    def run(substeps: int) -> float:
        rng = np.random.default_rng(0)
        u = 0.5 + 1e-3 * rng.standard_normal((ny, nx))
        v = 1e-3 * rng.standard_normal((ny, nx))
        tu, tv = np.empty_like(u), np.empty_like(v)
        for _ in range(1200):
            for _ in range(substeps):
                wind_substep(u, v, tu, tv, 2.8, 8.0, 0.5 / substeps, 0.5, 0.0, 1)
                u, tu, v, tv = tu, u, tv, v
        return float(np.abs(v).max())

    stable, unstable = run(n_sub), run(1)
    assert stable < 1e-3  # perturbations of 1e-3 decay
    assert unstable > 100 * stable and unstable > 0.1  # they grow by orders of magnitude


def test_stable_plume_lies_downwind_and_thins_crosswind() -> None:
    config = environment("stable")
    inst = generate_instance(config, 1)
    maps = plume_maps(inst.tape, inst.world, cell_m=0.5)
    freq = maps.detection_frequency
    xs, ys = inst.tape.sources[0]
    cx = (np.arange(freq.shape[1]) + 0.5) * 0.5
    cy = (np.arange(freq.shape[0]) + 0.5) * 0.5
    upwind = freq[:, cx < xs - 1.0].max()
    col = freq[:, np.argmin(abs(cx - (xs + 10)))]
    at = lambda dy: col[np.argmin(abs(cy - (ys + dy)))]  # noqa: E731
    assert upwind < 0.01
    assert at(0) > 0.9
    profile = [at(dy) for dy in range(0, 12)]
    assert all(a >= b for a, b in itertools.pairwise(profile))  # thins out
    assert profile[-1] < 0.05
    mean_col = maps.mean_concentration[:, np.argmin(abs(cx - (xs + 10)))]
    mean_at = [mean_col[np.argmin(abs(cy - (ys + dy)))] for dy in (0, 2, 4, 6)]
    assert mean_at[0] > mean_at[1] > mean_at[2] > mean_at[3]
    # mean concentration falls with distance downwind along the centre line
    row = maps.mean_concentration[np.argmin(abs(cy - ys))]
    assert row[np.argmin(abs(cx - (xs + 5)))] > row[np.argmin(abs(cx - (xs + 20)))]


@pytest.mark.parametrize("name", ["meandering", "intermittent"])
def test_other_plumes_are_intermittent_downwind(name: str) -> None:
    inst = generate_instance(environment(name), 1)
    maps = plume_maps(inst.tape, inst.world, cell_m=1.0)
    downwind = maps.detection_frequency[:, 25:]
    assert 0.0 < downwind.max() < 1.0
    assert maps.detection_frequency[:, :5].max() < downwind.max()
