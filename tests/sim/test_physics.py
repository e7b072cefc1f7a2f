"""Physics laws of the simulator, checked with numbers."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from common.sim import (
    BOUNDARY_INFLOW,
    BOUNDARY_OUTFLOW,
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
from common.sim._generate import _require_finite_wind
from common.sim._wind import needs_outflow_edges, outflow_only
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
    """One filament (the first of a 0.001 Hz source) peaks at s·Q/(√(8π³)R³), Q in ng and
    s the concentration scale."""
    config = environment("stable", **CALM, **{"sources.0.filament_rate_hz": 0.001,
                                            "warmup_s": 0.0})
    inst = generate_instance(config, 1)
    tape = inst.tape
    frame = 20
    k = tape.offsets[frame]
    assert tape.offsets[frame + 1] - k == 1
    q_ng = 2.47 * 1e6 / 0.001 * config.sensor.concentration_scale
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
    # read in SI units (scale 1), whose plume is wide enough for a 12 m crosswind profile
    config = environment("stable", **{"sensor.concentration_scale": 1.0})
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


def test_intermittent_wind_stays_finite_and_bounded_on_the_validation_pool() -> None:
    """Instances 0..29 (every intermittent scenario's "30 instances") keep a sane wind.

    With zero-gradient edges that let the flow in, a reversed flow next to an
    edge obeyed u_t ≈ −u²/(2Δg) and ran away: instance 26 reached 4 m/s at
    frame 157 and ±inf at frame 174 (its Infotaxis robots then divided by a
    zero correlation length), instance 16 went NaN. The explicit scheme's
    sub-steps are sized for speeds up to 3× the inflow (stable_substeps).
    """
    config = environment("intermittent")
    limit = 3.0 * config.wind.speed_mps
    worst = {}
    for seed in range(30):
        tape = generate_instance(config, seed).tape
        speed = np.hypot(tape.wind_u.astype(np.float64), tape.wind_v.astype(np.float64))
        worst[seed] = float(speed.max()) if np.isfinite(speed).all() else math.inf
    bad = {s: w for s, w in worst.items() if not w < limit}
    assert not bad, f"wind speed >= {limit} m/s (or not finite) on instances {bad}"
    assert max(worst.values()) > 1.5  # it does gust above the 1 m/s inflow


def test_zero_gradient_edges_let_the_flow_out_not_in() -> None:
    """BOUNDARY_OUTFLOW: the downwind, top and bottom edges copy their inner neighbour's
    tangential component, and its normal component only while it leaves the arena
    (zero, not reversed, when it would enter; zero itself stays zero)."""
    u = np.array([[1.0, 1.0, 1.0, 1.0],
                  [1.0, 0.9, 0.0, 0.4],
                  [1.0, 1.1, -0.5, -0.3],
                  [1.0, 1.0, 1.0, 1.0]])
    v = np.array([[0.0, 0.0, 0.0, 0.0],
                  [0.0, 0.3, -0.2, 0.1],
                  [0.0, -0.4, 0.0, 0.2],
                  [0.0, 0.0, 0.0, 0.0]])
    out_u, out_v = np.empty_like(u), np.empty_like(v)
    wind_substep(u, v, out_u, out_v, 10.0, 0.0, 0.0, 1.0, 0.0, BOUNDARY_OUTFLOW)  # h = 0
    # downwind column (x = max): normal component u, outward = +x
    np.testing.assert_array_equal(out_u[1:3, 3], [0.0, 0.0])  # 0.0 stays 0; −0.5 enters: 0
    np.testing.assert_array_equal(out_v[1:3, 3], v[1:3, 2])  # tangential: copied
    # bottom row (y = 0), outward = −y; top row (y = max), outward = +y
    np.testing.assert_array_equal(out_v[0, 1:3], [0.0, -0.2])  # 0.3 would enter: 0
    np.testing.assert_array_equal(out_v[3, 1:3], [0.0, 0.0])  # −0.4 would enter; 0.0 stays
    np.testing.assert_array_equal(out_u[0, 1:3], u[1, 1:3])
    np.testing.assert_array_equal(out_u[3, 1:3], u[2, 1:3])
    np.testing.assert_array_equal(out_u[:, 0], 1.0)  # upwind column held at the inflow
    np.testing.assert_array_equal(out_v[:, 0], 0.0)
    wind_substep(u, v, out_u, out_v, 10.0, 0.0, 0.0, 1.0, 0.0, BOUNDARY_INFLOW)
    np.testing.assert_array_equal(out_u[1:3, 3], [0.0, -0.5])  # BOUNDARY_INFLOW copies
    np.testing.assert_array_equal(out_v[[0, 3], 1:3], [[0.3, -0.2], [-0.4, 0.0]])


@pytest.mark.parametrize(("name", "outflow"), [("stable", False), ("wind_tunnel", False),
                                               ("meandering", True), ("intermittent", True)])
def test_outflow_edges_where_a_reversed_flow_could_run_away(name: str, outflow: bool) -> None:
    """3× the inflow vs 2κ/Δg: stable 1.5 vs 2.86 m/s, wind tunnel 0.9 vs 16,
    meandering 4.5 vs 0.8, intermittent 3 vs 0.8; the bundled environments set
    wind.boundary: outflow exactly where the criterion asks for it."""
    w = environment(name).wind
    assert needs_outflow_edges(w.grid_spacing_m, w.diffusivity_m2ps, w.speed_mps) is outflow
    assert (w.boundary == "outflow") is outflow
    assert needs_outflow_edges(10.0, 8.0, 0.26) is False  # 0.78 m/s < 0.8
    assert needs_outflow_edges(10.0, 8.0, 0.27) is True


def test_outflow_only_keeps_leaving_flow_and_zeroes_entering_flow() -> None:
    for outward in (1.0, -1.0):
        assert outflow_only(0.0, outward) == 0.0
        assert outflow_only(0.7 * outward, outward) == 0.7 * outward  # leaves: copied
        assert outflow_only(1e-300 * outward, outward) == 1e-300 * outward
        assert outflow_only(-1e-300 * outward, outward) == 0.0  # enters, however little
        assert outflow_only(-2.5 * outward, outward) == 0.0


def test_a_diverged_wind_fails_at_generation_naming_the_frame() -> None:
    env = environment("stable")
    wind = np.ones((10, 3, 3), dtype=np.float32)
    _require_finite_wind(wind, wind, env, 1)  # finite: no error
    bad = wind.copy()
    bad[7:, 2, 1] = np.inf
    bad[8:, 0, 0] = np.nan
    with pytest.raises(ValueError, match=r"'stable', instance 3: .* from frame 7 of 10\)$"):
        _require_finite_wind(wind, bad, env, 3)


def test_intermittent_with_copying_edges_diverges_and_the_error_says_what_to_set() -> None:
    """Instance 26 of intermittent, whose wind ran to ±inf before the outflow edges."""
    env = environment("intermittent")
    copying = env.model_copy(update={"wind": env.wind.model_copy(update={"boundary": "inflow"})})
    with pytest.raises(ValueError, match=r"instance 26: the wind model diverged .*"
                                         r"set wind\.boundary: outflow"):
        generate_instance(copying, 26)
    assert np.isfinite(generate_instance(env, 26).tape.wind_u).all()
