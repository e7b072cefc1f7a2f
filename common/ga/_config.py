"""GA parameters: thesis 4.3.1 (EI/IDB) plus the Table 4.2 settings it shares with GSynGP."""

from __future__ import annotations

from dataclasses import asdict
from typing import Annotated, Any

from pydantic import Field
from pydantic.dataclasses import dataclass

from common.selection import check_room, resolve_immigrants

__all__ = ["EI_BOUNDS", "EI_GENES", "GAConfig"]

EI_GENES = ("df", "r", "tau")
# thesis 4.3.1: Df ∈ [0.01, 10] m²/s, R ∈ [0.1, 500] /s, τ ∈ [0.5, 1000] s
EI_BOUNDS = ((0.01, 10.0), (0.1, 500.0), (0.5, 1000.0))


Rate = Annotated[float, Field(ge=0.0, le=1.0)]
Count = Annotated[int, Field(ge=0)]


@dataclass(frozen=True)
class GAConfig:
    """A real-vector GA: LHS init, arithmetic crossover, Gaussian mutation, bounds.

    `mutation_rate` is per gene (1 %), each gene's σ = `sigma_fraction` ×
    its domain width (1/10). ``random_immigrants`` / ``elitist_immigrants``
    default (None) to 7 % and 3 % of the population, as in the GP engine.
    """

    genes: Annotated[tuple[str, ...], Field(min_length=1)] = EI_GENES
    bounds: tuple[tuple[float, float], ...] = EI_BOUNDS
    population_size: Annotated[int, Field(ge=1)] = 500
    crossover_rate: Rate = 0.7
    alpha: Rate = 0.5
    mutation_rate: Rate = 0.01
    sigma_fraction: Annotated[float, Field(gt=0.0)] = 0.1
    elite_size: Count = 3
    tournament_size: Annotated[int, Field(ge=1)] = 2
    random_immigrants: Count | None = None
    elitist_immigrants: Count | None = None

    def __post_init__(self) -> None:
        """What field types cannot say (pydantic checked each field already)."""
        if len(self.genes) != len(self.bounds):
            raise ValueError("genes and bounds must have the same length")
        for name, (lo, hi) in zip(self.genes, self.bounds, strict=True):
            if not lo < hi:
                raise ValueError(f"bounds of {name}: need lo < hi, got [{lo}, {hi}]")
        check_room(self.population_size, self.elite_size, self.immigrants)

    @property
    def immigrants(self) -> tuple[int, int]:
        """(random, elitist) immigrants per generation."""
        return resolve_immigrants(self.population_size, self.random_immigrants,
                                  self.elitist_immigrants)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict (tuples become lists)."""
        d = asdict(self)
        d["genes"] = list(self.genes)
        d["bounds"] = [list(b) for b in self.bounds]
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GAConfig:
        """Inverse of :meth:`to_dict`."""
        d = dict(data)
        d["genes"] = tuple(d["genes"])
        d["bounds"] = tuple(tuple(b) for b in d["bounds"])
        return cls(**d)
