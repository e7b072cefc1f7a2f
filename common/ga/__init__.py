"""Genetic algorithm over bounded real vectors (EI and IDB's Infotaxis parameters)."""

from common.ga._config import EI_BOUNDS, EI_GENES, GAConfig
from common.ga._engine import GAEngine
from common.ga._state import GAState, ga_state_from_bytes, ga_state_to_bytes

__all__ = [
    "EI_BOUNDS",
    "EI_GENES",
    "GAConfig",
    "GAEngine",
    "GAState",
    "ga_state_from_bytes",
    "ga_state_to_bytes",
]
