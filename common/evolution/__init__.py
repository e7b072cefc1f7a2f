"""Evolution runs over the ask/tell engines: the engine facade and the local loop."""

from common.evolution._local import (
    EvolutionResult,
    GenerationStats,
    LocalEvaluator,
    evolve,
    generation_stats,
    population_sha256,
)
from common.evolution._runs import (
    RunEngine,
    evaluate_payload,
    fitness_range,
    genome_of_payload,
    payload_of_genome,
    payload_sha256,
    primitive_set_of,
    scenario_of,
)

__all__ = [
    "EvolutionResult",
    "GenerationStats",
    "LocalEvaluator",
    "RunEngine",
    "evaluate_payload",
    "evolve",
    "fitness_range",
    "generation_stats",
    "genome_of_payload",
    "payload_of_genome",
    "payload_sha256",
    "population_sha256",
    "primitive_set_of",
    "scenario_of",
]
