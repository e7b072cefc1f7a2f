"""Evolution runs: the methods (engines, payloads, controllers) and the local loop."""

from common.evolution._cache import CachePlan, EvaluationCache
from common.evolution._local import (
    EvolutionResult,
    GenerationStats,
    LocalEvaluator,
    evaluate_items,
    evolve,
    generation_stats,
    population_sha256,
)
from common.evolution._methods import (
    METHODS,
    Method,
    Payload,
    evaluate_payload,
    method_class,
    method_of,
    plume_model_of,
    register_method,
    scenario_of,
)
from common.evolution._parameters import format_infotaxis_genes, parse_infotaxis_genes
from common.evolution._payloads import genome_of_payload, payload_of_genome, payload_sha256

__all__ = [
    "METHODS",
    "CachePlan",
    "EvaluationCache",
    "EvolutionResult",
    "GenerationStats",
    "LocalEvaluator",
    "Method",
    "Payload",
    "evaluate_items",
    "evaluate_payload",
    "evolve",
    "format_infotaxis_genes",
    "generation_stats",
    "genome_of_payload",
    "method_class",
    "method_of",
    "parse_infotaxis_genes",
    "payload_of_genome",
    "payload_sha256",
    "plume_model_of",
    "population_sha256",
    "register_method",
    "scenario_of",
]
