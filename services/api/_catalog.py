"""Workers (live and past, from the store and the coordinator's snapshot) and environments."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from common.config import (
    ConfigError,
    EnvironmentConfig,
    ExperimentConfig,
    bundled_files,
    environment_names,
    load_environment,
    load_experiment,
)
from services.api._errors import NotFoundError
from services.coordinator import CoordinatorApi

__all__ = ["Catalog"]


class Catalog:
    """Read-only views: workers, bundled experiments (the templates a run starts from) and
    bundled environments (configs, plume maps, filament tracks, pictures)."""

    def __init__(self, coordinator: CoordinatorApi) -> None:
        self.coordinator = coordinator

    def workers(self, live_only: bool = False) -> dict[str, Any]:
        snap = self.coordinator.snapshot()
        in_flight = snap["dispatcher"]["in_flight_by_worker"]
        quarantined = snap["dispatcher"]["quarantined"]
        rows = [{"worker_id": w.worker_id, "host": w.host, "processes": w.processes,
                 "joined_at": w.joined_at, "left_at": w.left_at, "live": w.left_at is None,
                 "evaluations": w.evaluations, "throughput_evals_per_s": w.throughput,
                 "jobs_in_flight": int(in_flight.get(w.worker_id, 0)),
                 "unreachable": w.worker_id in snap["away"],
                 "quarantined": quarantined.get(w.worker_id)}
                for w in self.coordinator.store.list_workers(live_only)]
        d = snap["dispatcher"]
        return {"workers": rows, "live_processes": self.coordinator.worker_processes(),
                "jobs_pending": d["pending"], "jobs_in_flight": d["in_flight"],
                "held_polls": d["held_polls"], "bad_messages": snap["bad_messages"],
                "results_by_path": snap["results_by_path"],
                "back_within_grace": snap["back_within_grace"], "verified": snap["verified"]}

    @staticmethod
    def environment_names() -> list[str]:
        return environment_names()

    @staticmethod
    def environment(name: str) -> EnvironmentConfig:
        if name not in environment_names():
            raise NotFoundError(f"unknown environment; allowed: {', '.join(environment_names())}",
                           ["path", "name"], name)
        try:
            return load_environment(name)
        except ConfigError as err:
            raise NotFoundError(str(err), ["path", "name"], name) from None

    def plume_map(self, name: str, seed: int, cell_m: float) -> dict[str, Any]:
        """Time-averaged concentration (ng/m³) and detection frequency of instance `seed`."""
        from common.sim import cached_instance, plume_maps

        inst = cached_instance(self.environment(name), seed)
        maps = plume_maps(inst.tape, inst.world, cell_m)
        return {"environment": name, "seed": seed, "cell_m": maps.cell_m,
                "shape": list(maps.mean_concentration.shape),
                "mean_concentration": maps.mean_concentration.round(6).tolist(),
                "detection_frequency": maps.detection_frequency.round(6).tolist(),
                "sources": inst.tape.sources.tolist()}

    def plume_png(self, name: str, seed: int) -> bytes:
        from common.sim import cached_instance, plume_maps
        from common.viz import plot_plume

        config = self.environment(name)
        inst = cached_instance(config, seed)
        with tempfile.TemporaryDirectory() as tmp:
            out = plot_plume(config, seed, plume_maps(inst.tape, inst.world),
                             inst.tape.sources, Path(tmp) / "plume.png",
                             title=f"{name}, instance {seed}")
            return out.read_bytes()

    @staticmethod
    def experiment_names() -> list[str]:
        return [p.stem for p in bundled_files("experiments")]

    def experiments(self) -> list[dict[str, Any]]:
        """Every bundled experiment with what a list needs to tell them apart."""
        out = []
        for name in self.experiment_names():
            exp = load_experiment(name)
            out.append({"name": name, "description": exp.description,
                        "method": exp.method, "algorithm": exp.algorithm,
                        "environment": exp.environment, "start": exp.start,
                        "robots": exp.robots, "population": exp.population,
                        "generations": exp.generations})
        return out

    def experiment(self, name: str) -> ExperimentConfig:
        names = self.experiment_names()
        if name not in names:
            raise NotFoundError(f"unknown experiment; allowed: {', '.join(names)}",
                                ["path", "name"], name)
        return load_experiment(name)

    @staticmethod
    def experiment_schema() -> dict[str, Any]:
        """What a form needs to build an experiment: the JSON schema of POST /api/runs's
        body, with the allowed values of `method`, `environment` and `start` filled in
        (the model takes any name and the service checks it), which fields each method
        reads alone, and each environment's starts."""
        from common.evolution import METHODS
        from services.api._schemas import ExperimentIn

        schema = ExperimentIn.model_json_schema()
        starts = {name: sorted(load_environment(name).start_regions)
                  for name in environment_names()}
        props = schema["properties"]
        props["method"]["enum"] = list(METHODS)
        props["environment"]["enum"] = list(starts)
        props["start"]["enum"] = sorted({s for names in starts.values() for s in names})
        own = {name: list(cls.parameters) for name, cls in METHODS.items()}
        specific = {f for fields in own.values() for f in fields}
        return {"schema": schema, "methods": own,
                "shared": [f for f in props if f not in specific], "starts": starts}

    @staticmethod
    def campaign_schema() -> dict[str, Any]:
        """The JSON schema of a campaign config (POST /api/campaigns) and its metrics."""
        from common.campaign import METRICS, CampaignConfig

        return {"schema": CampaignConfig.model_json_schema(), "metrics": dict(METRICS)}

    def filaments(self, name: str, seed: int, stride: int) -> dict[str, Any]:
        """The live filaments of instance `seed` every `stride` frames: frame k's are
        ``x/y/r[offsets[k]:offsets[k+1]]`` (m, rounded to 1 mm), frame index ``k·stride``."""
        from common.sim import cached_instance

        tape = cached_instance(self.environment(name), seed).tape
        frames = range(0, len(tape.offsets) - 1, stride)
        idx = [np.arange(tape.offsets[f], tape.offsets[f + 1]) for f in frames]
        counts = np.array([len(i) for i in idx], dtype=np.int64)
        take = np.concatenate(idx) if idx else np.zeros(0, dtype=np.int64)
        return {"environment": name, "seed": seed, "dt_s": tape.dt_s, "stride": stride,
                "frames": len(frames),
                "offsets": np.concatenate([[0], np.cumsum(counts)]).tolist(),
                **{k: a[take].astype(np.float64).round(3).tolist()  # float64: short decimals
                   for k, a in (("x", tape.fil_x), ("y", tape.fil_y), ("r", tape.fil_r))}}
