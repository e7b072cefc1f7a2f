"""Same (config, seed) gives byte-identical instances; other seeds differ."""

from __future__ import annotations

import numpy as np
import pytest

from common.config import load_environment
from common.sim import cached_instance, generate_instance, start_poses


@pytest.mark.parametrize("name", ["stable", "meandering", "intermittent", "wind_tunnel"])
def test_same_seed_same_bytes_other_seed_differs(name: str) -> None:
    config = load_environment(name)
    a, b, c = (generate_instance(config, s) for s in (5, 5, 6))
    for fa, fb in zip(a.tape, b.tape, strict=True):
        if isinstance(fa, np.ndarray):
            assert fa.dtype == fb.dtype and fa.tobytes() == fb.tobytes()
        else:
            assert fa == fb
    if config.sources[0].region.x_min != config.sources[0].region.x_max:
        assert not np.array_equal(a.tape.sources, c.tape.sources)
    assert a.tape.fil_x.tobytes() != c.tape.fil_x.tobytes()


def test_tape_is_compact_float32_structure_of_arrays() -> None:
    inst = generate_instance(load_environment("stable"), 1)
    tape = inst.tape
    for arr in (tape.wind_u, tape.wind_v, tape.fil_x, tape.fil_y, tape.fil_r, tape.fil_peak):
        assert arr.dtype == np.float32
    assert tape.wind_u.shape[0] == 1201 and tape.offsets.shape[0] == 1202
    live = np.diff(tape.offsets)
    assert 40 < live.mean() < 70  # ~1 Hz × (40 − x_src) / 0.5 m/s filaments alive
    assert inst.nbytes < 8e6


def test_cache_returns_the_same_instance() -> None:
    config = load_environment("meandering")
    assert cached_instance(config, 3) is cached_instance(config, 3)
    assert cached_instance(config, 3) is not cached_instance(config, 4)


def test_start_regions_alternate_corners_by_parity() -> None:
    config = load_environment("stable")
    rng = np.random.default_rng(0)
    odd = np.concatenate([start_poses(config, "corner", e, 5, rng) for e in (0, 2, 4)])
    even = np.concatenate([start_poses(config, "corner", e, 5, rng) for e in (1, 3, 5)])
    assert np.all((odd[:, 0] >= 38) & (odd[:, 1] <= 10))  # evaluations 1, 3, 5: lower corner
    assert np.all((even[:, 0] >= 38) & (even[:, 1] >= 30))  # 2, 4, 6: upper corner
    again = np.random.default_rng(0)
    assert np.array_equal(odd[:5], start_poses(config, "corner", 0, 5, again))
