"""Evolution runs over the ask/tell engines: the engine facade and the local loop."""

from common.evolution._local import (
    EvolutionResult,
    GenerationStats,
    LocalEvaluator,
    evolve,
    generation_stats,
    population_sha256,
)
from common.evolution._parameters import format_infotaxis_genes, parse_infotaxis_genes
from common.evolution._runs import (
    RunEngine,
    controller_of,
    evaluate_payload,
    fitness_range,
    genome_of_payload,
    is_ga,
    payload_of_genome,
    payload_sha256,
    plume_model_of,
    primitive_set_of,
    scenario_of,
)

__all__ = [
    "EvolutionResult",
    "GenerationStats",
    "LocalEvaluator",
    "RunEngine",
    "controller_of",
    "evaluate_payload",
    "evolve",
    "fitness_range",
    "format_infotaxis_genes",
    "generation_stats",
    "genome_of_payload",
    "is_ga",
    "parse_infotaxis_genes",
    "payload_of_genome",
    "payload_sha256",
    "plume_model_of",
    "population_sha256",
    "primitive_set_of",
    "scenario_of",
]
