"""`plumeforge fidelity`: the world compared with the thesis's, as a user runs it."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

from common.benchmarking import CONTROLLER_SCENARIOS, DETECTABLE, plume_figures
from common.config import load_environment
from common.sim import cached_instance, plume_maps

PLUMEFORGE = [sys.executable, "-m", "plumeforge"]


def test_fidelity_json_has_the_plume_and_every_thesis_controller() -> None:
    done = subprocess.run([*PLUMEFORGE, "fidelity", "--instances", "1", "--json"],
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, "COLUMNS": "200"})
    assert done.returncode == 0, done.stderr[-2000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["instances"] == 1
    for key in ("stable_detectable_fraction", "stable_reaches_wall_fraction"):
        assert 0.0 <= out[key] <= 1.0, key
    for name, (env, start, _robots, _gpi) in CONTROLLER_SCENARIOS.items():
        assert 0.0 <= out[f"{name}_{env}_{start}_success"] <= 1.0
    assert 0.0 <= out["alg_6_9_wind_tunnel_scattered_success"] <= 1.0
    # the text lines say the same figures as the JSON
    assert f"stable_detectable_fraction {out['stable_detectable_fraction']}" in " ".join(
        done.stdout.split())


def test_plume_figures_are_what_the_maps_say() -> None:
    figures = plume_figures(1)
    inst = cached_instance(load_environment("stable"), 0)
    detectable = plume_maps(inst.tape, inst.world, cell_m=1.0).detection_frequency >= DETECTABLE
    assert figures["stable_detectable_fraction"] == round(float(detectable.mean()), 4)
    reach = figures["stable_downwind_reach_m"]
    last = (np.flatnonzero(detectable.any(axis=0))[-1] + 0.5) - inst.tape.sources[0][0]
    assert reach == round(float(last), 4)
    widths = [figures[f"stable_half_width_m_at_{d}m"] for d in (1, 5, 10, 20)]
    assert all(w >= 0 for w in widths) and widths[-1] >= widths[0]  # the plume spreads


def test_the_default_scale_gives_the_thesiss_stable_plume_and_si_units_do_not() -> None:
    """Most of the stable arena has no detectable odour and the plume reaches the downwind
    wall in a minority of instances (thesis 4.3.1.1, 6.2); read in SI units (scale 1) it
    reaches the wall in every one (docs/fidelity.md, "Concentration scale")."""
    calibrated = plume_figures(10, environments=("stable",))
    si = plume_figures(10, {"sensor.concentration_scale": 1.0}, environments=("stable",))
    assert calibrated["stable_detectable_fraction"] < 0.1
    assert calibrated["stable_reaches_wall_fraction"] < 0.5
    assert si["stable_reaches_wall_fraction"] == 1.0
    assert si["stable_detectable_fraction"] > 2 * calibrated["stable_detectable_fraction"]


def test_a_bad_world_override_names_the_field() -> None:
    for item, words in (("sensor.filter=2", ["sensor.filter", "not a field"]),
                        ("sensor.filter_alpha=7", ["sensor.filter_alpha", "less than or equal"]),
                        ("novalue", ["FIELD=VALUE"]),
                        # valid in the 40 m arenas, not in the 4 m wind tunnel the report
                        # also reads: refused before any work, not as a traceback midway
                        ("sources.0.region.x_max=20", ["wind_tunnel", "inside the arena"])):
        done = subprocess.run([*PLUMEFORGE, "fidelity", "--instances", "1", "--set", item],
                              capture_output=True, text=True, timeout=120,
                              env={**os.environ, "COLUMNS": "200"})
        assert done.returncode == 2, item
        assert all(w in " ".join(done.stderr.split()) for w in words), done.stderr
