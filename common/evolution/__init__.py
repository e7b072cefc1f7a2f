"""Evolution loops over the ask/tell engines, evaluating in-process or on a local pool."""

from common.evolution._local import (
    EvolutionResult,
    GenerationStats,
    LocalEvaluator,
    evolve,
    genome_sha256,
    scenario_of,
)

__all__ = [
    "EvolutionResult",
    "GenerationStats",
    "LocalEvaluator",
    "evolve",
    "genome_sha256",
    "scenario_of",
]
