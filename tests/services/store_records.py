"""Record factories shared by the store tests (and the child processes they start), and
the database an older commit wrote (tests/fixtures/legacy/)."""

from __future__ import annotations

import gzip
import json
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from services.store import (
    CampaignRecord,
    GenerationRecord,
    IndividualRecord,
    RunRecord,
    Store,
    TrajectoryRecord,
)

FITNESS_VALUES = [float("inf"), float("-inf"), 0.1, 1 / 3, 5e-324, 1.7976931348623157e308,
                  -2.5, 1e-300, 12345.678901234567]


def run(run_id: str = "r1", created_at: float = 100.0, status: str = "queued") -> RunRecord:
    return RunRecord(run_id=run_id, name=f"run {run_id}",
                     experiment={"algorithm": "gsyngp", "population": 4,
                                 "robots": [1, 2, None], "nested": {"a": [[1.5, None]]}},
                     seed=12345, status=status,  # type: ignore[arg-type]
                     created_at=created_at, updated_at=created_at)


def campaign(campaign_id: str = "c1", created_at: float = 50.0,
             status: str = "running") -> CampaignRecord:
    """A campaign whose config has the shape of a CampaignConfig with its base written
    out: nested mappings, lists of mixed values, edge floats, a None."""
    return CampaignRecord(
        campaign_id=campaign_id, name=f"campaign {campaign_id}",
        config={"name": campaign_id, "description": "G1 vs SGP \u2028 \"é\"",
                "base": {"algorithm": "gsyngp", "population": 4, "robots": [1, 2, None],
                         "nested": {"a": [[1.5, None]]}},
                "set": {"population": 60, "generations": 8, "validation_instances": 10},
                "factors": {"approach": {"G": {"method": "gp"},
                                         "GPI": {"method": "gpi", "infotaxis": {
                                             "params_file": "ei_{environment}_{start}"}}},
                            "environment": ["stable", "meandering"]},
                "trials": 3, "first_seed": 2**40, "alpha": 0.05, "normality": "ks",
                "compare": [{"factor": "approach", "within": ["environment"],
                             "metrics": ["success_rate"]}],
                "floats": [1 / 3, 5e-324, 1.7976931348623157e308, -2.5, 1e-300]},
        status=status,  # type: ignore[arg-type]
        created_at=created_at, updated_at=created_at)


def generation(run_id: str, g: int, best: float | None = None) -> GenerationRecord:
    return GenerationRecord(run_id=run_id, generation=g,
                            best_fitness=float(10 - g) if best is None else best,
                            mean_fitness=20.5 + g, median_fitness=19.25, mean_size=31.0 / 3,
                            best_size=17 + g, evaluations=40, seconds=1.25,
                            committed_at=1000.0 + g, extra={"diversity": 0.3, "timings": [1, 2]})


def individuals(run_id: str, g: int, n: int = 4) -> list[IndividualRecord]:
    return [IndividualRecord(run_id=run_id, generation=g, index=i,
                             payload={"sym": [i, g, 3], "par": [[0.5 * i, None], [None, None]],
                                      "label": f"ind-{i}", "ok": True, "empty": []},
                             fitness=FITNESS_VALUES[(i + g) % len(FITNESS_VALUES)],
                             metrics=[{"fitness": 1.0 + i, "success": 0.0, "time_s": 120.0},
                                      {"fitness": 2.0 + i, "success": 1.0, "time_s": 33.5}])
            for i in range(n)]


def trajectory(run_id: str, g: int, kind: str = "best", index: int = 0,
               steps: int = 50, robots: int = 3) -> tuple[TrajectoryRecord, np.ndarray]:
    rng = np.random.default_rng([abs(g), index, steps])
    array = rng.normal(size=(steps, robots, 3)).astype(np.float32)
    record = TrajectoryRecord(run_id=run_id, generation=g, kind=kind,  # type: ignore[arg-type]
                              index=index, data=zlib.compress(array.tobytes()),
                              shape=(steps, robots, 3),
                              meta={"seed": 7 + index, "poses": [[0.0, 1.5, None]],
                                    "outcome": "found"})
    return record, array


def state(g: int) -> bytes:
    """Engine state bytes with every byte value (NULs included)."""
    return bytes(range(256)) * 8 + g.to_bytes(4, "little") + b"\x00\x00"


def commit(store: Store, run_id: str, g: int, n: int = 4) -> None:
    store.commit_generation(generation(run_id, g), individuals(run_id, g, n), state(g))


LEGACY = Path(__file__).resolve().parents[1] / "fixtures" / "legacy"
LEGACY_COMMIT = "bdf348d"  # the code that wrote it (tests/fixtures/legacy/README.md)


def legacy_database(folder: Path) -> Path:
    """A fresh copy, in `folder`, of the SQLite database written by the code of commit
    bdf348d: run r1 of the factories above, and run bdf348d0g1aa (GSynGP, paused after
    3 generations) with {sym, par} payloads and a format-1 engine-state blob."""
    path = folder / f"{LEGACY_COMMIT}.db"
    path.write_bytes(gzip.decompress((LEGACY / f"{LEGACY_COMMIT}.db.gz").read_bytes()))
    return path


def legacy_next() -> dict[str, Any]:
    """What the code of bdf348d did next with run bdf348d0g1aa: the payloads it asked
    for generation 3 (in the compact {sym, params} form), their fitness, and the
    payloads it then asked for generation 4."""
    data: dict[str, Any] = json.loads((LEGACY / f"{LEGACY_COMMIT}-next.json").read_text())
    return data
