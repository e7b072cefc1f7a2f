"""A toy evolution method, written as docs/methods.md says a new method is written.

"pick": an individual is the name of one of the bundled single-robot
controllers ({"name": "alg_6_1"}); generation g asks for `population` names
drawn at random (seeded by the run seed and g), and the survivors are the
best `population` of the old and the new ones. Nothing here is imported by
plumeforge itself: this module is the method's one module, and the last line
its registration.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.controllers import CompiledController, compile_controller, load_named_controller
from common.evolution import Method, Payload, register_method

NAMES = ("alg_6_1", "alg_6_2", "alg_6_3", "alg_6_7", "random_walk")  # the "osl" set's


@dataclass
class PickState:
    generation: int
    population: list[str]
    fitness: list[float]


class PickMethod(Method):
    name = "pick"
    individual = "controller"
    size_unit = "nodes"
    edit_hint = "Name one of the bundled controllers"

    def _draw(self, generation: int) -> list[str]:
        rng = np.random.default_rng([self.exp.seed, generation])
        return [NAMES[int(k)] for k in rng.integers(0, len(NAMES), self.exp.population)]

    def init(self) -> PickState:
        return PickState(0, [], [])

    def ask(self, state: PickState) -> list[Payload]:
        return [{"name": n} for n in self._draw(state.generation)]

    def tell(self, state: PickState, fitness: np.ndarray) -> PickState:
        pool = list(zip(state.fitness, state.population, strict=True)) + list(
            zip(fitness.tolist(), self._draw(state.generation), strict=True))
        keep = sorted(pool, key=lambda fn: fn[0])[:self.exp.population]  # stable: ties keep order
        return PickState(state.generation + 1, [n for _, n in keep], [f for f, _ in keep])

    def dumps(self, state: PickState) -> bytes:
        return json.dumps(state.__dict__).encode()

    def loads(self, data: bytes) -> PickState:
        return PickState(**json.loads(data))

    def payloads(self, state: PickState, indices: list[int] | None = None) -> list[Payload]:
        chosen = range(len(state.population)) if indices is None else indices
        return [{"name": state.population[i]} for i in chosen]

    def sizes(self, state: PickState) -> np.ndarray:
        return np.array([self.size({"name": n}) for n in state.population])

    def genotype_keys(self, state: PickState) -> list[bytes]:
        return [n.encode() for n in state.population]

    def size(self, payload: Payload) -> int:
        return len(load_named_controller(payload["name"])[1])

    def controller(self, payload: Payload) -> CompiledController:
        if payload.get("name") not in NAMES:
            raise ValueError(f"unknown controller {payload.get('name')!r}; allowed: {NAMES}")
        pset, genome = load_named_controller(payload["name"])
        return compile_controller(pset, genome)

    def describe(self, payload: Payload) -> str:
        return str(payload["name"])

    def parse(self, text: str) -> CompiledController:
        return self.controller({"name": text.strip()})

    def save(self, path: Path, payload: Payload, fitness: float, validation_success: float,
             source: str) -> None:
        path.write_text(json.dumps({**payload, "fitness": fitness, "source": source}) + "\n")


register_method(PickMethod)
