"""The baseline a validation is shown beside: the random walk (configs/controllers/
random_walk.txt, the fidelity harness's baseline) validated on the same scenario and
instances. Validation is deterministic, so each (scenario, instances) is computed once
per process, whoever asks first (the run loop at a run's end, the API for a requested
validation)."""

from __future__ import annotations

import threading
from typing import Any

from common.controllers._compile import compile_controller
from common.controllers._evaluation import Scenario, validate
from common.controllers._library import load_named_controller

__all__ = ["BASELINE_CONTROLLER", "baseline_record"]

BASELINE_CONTROLLER = "random_walk"
_lock = threading.Lock()
_computing: dict[str, threading.Lock] = {}  # one computation per key at a time
_records: dict[str, dict[str, Any]] = {}


def baseline_record(scenario: Scenario, instances: int) -> dict[str, Any]:
    """The random walk's validation record on `scenario`'s instances 0..instances−1, with
    ``controller`` naming it."""
    key = (f"{scenario.environment.model_dump_json()}|{scenario.start}|{scenario.robots}|"
           f"{scenario.fitness}|{instances}")
    with _lock:
        computing = _computing.setdefault(key, threading.Lock())
    with computing:
        if key not in _records:
            ctl = compile_controller(*load_named_controller(BASELINE_CONTROLLER))
            _records[key] = {"controller": BASELINE_CONTROLLER,
                             **validate(ctl, scenario, instances).record()}
        return _records[key]
