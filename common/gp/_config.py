"""Engine parameters, defaulting to the thesis's Tables 3.1 and 4.2."""

from __future__ import annotations

from dataclasses import asdict
from typing import Annotated, Any, Literal

from pydantic import Field
from pydantic.dataclasses import dataclass

from common.selection import check_room, resolve_immigrants

__all__ = ["Algorithm", "GPConfig"]

Algorithm = Literal["sgp", "g1", "gr", "gh"]


Rate = Annotated[float, Field(ge=0.0, le=1.0)]
Count = Annotated[int, Field(ge=0)]


@dataclass(frozen=True)
class GPConfig:
    """Everything the evolutionary loop needs besides the primitive set and fitness.

    ``random_immigrants`` / ``elitist_immigrants`` default (None) to 7 % and
    3 % of the population: 35 and 15 at 500 (thesis 3.2.1.1).
    ``mutation`` picks the chapter-3 (50/50, σ = 10 % of the domain) or
    chapter-4 (25/75, σ = max(0.1, |v|/2)) node mutation.
    """

    algorithm: Algorithm = "g1"
    population_size: Annotated[int, Field(ge=1)] = 500
    crossover_rate: Rate = 0.7
    mutation_rate: Rate = 0.3
    elite_size: Count = 3
    tournament_size: Annotated[int, Field(ge=1)] = 2
    init_min_depth: Annotated[int, Field(ge=1)] = 2
    init_max_depth: Annotated[int, Field(ge=1)] = 6
    max_depth: Annotated[int, Field(ge=1)] = 17
    inner_node_bias: Rate = 0.9
    random_immigrants: Count | None = None
    elitist_immigrants: Count | None = None
    mutation: Literal["chapter3", "chapter4"] = "chapter4"

    def __post_init__(self) -> None:
        """What field types cannot say (pydantic checked each field already)."""
        if not self.init_min_depth <= self.init_max_depth <= self.max_depth:
            raise ValueError("need 1 <= init_min_depth <= init_max_depth <= max_depth, got "
                             f"{self.init_min_depth}, {self.init_max_depth}, {self.max_depth}")
        check_room(self.population_size, self.elite_size, self.immigrants)

    @property
    def immigrants(self) -> tuple[int, int]:
        """(random, elitist) immigrants per generation."""
        return resolve_immigrants(self.population_size, self.random_immigrants,
                                  self.elitist_immigrants)

    @property
    def offspring_per_generation(self) -> int:
        """New genomes per generation: everything but the elite."""
        return self.population_size - self.elite_size

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (JSON-ready)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GPConfig:
        """Inverse of :meth:`to_dict`."""
        return cls(**data)
