"""Experiment configuration: what to evolve, where, and with which parameters.

Defaults are the thesis's (Table 4.2; F2 with 3 evaluations, thesis 4.2.1).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from common.config._environment import _Model

__all__ = ["ExperimentConfig"]


class ExperimentConfig(_Model):
    """A GP experiment (GSynGP G1/GR/GH or standard GP) on one scenario."""

    name: Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.-]+$")]
    description: str = ""
    algorithm: Literal["sgp", "g1", "gr", "gh"] = "g1"
    environment: Annotated[str, Field(min_length=1)] = "stable"
    start: Annotated[str, Field(min_length=1)] = "corner"
    robots: Annotated[int, Field(ge=1, le=64)] = 1
    primitives: Literal["osl", "osl_team"] = "osl"
    fitness: Literal["F1", "F2", "F3"] = "F2"
    evaluations: Annotated[int, Field(ge=1, le=100)] = 3
    population: Annotated[int, Field(ge=10, le=100_000)] = 500
    generations: Annotated[int, Field(ge=1, le=100_000)] = 100
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0
    instance_pool: Annotated[int, Field(ge=1, le=10_000)] = 30
    validation_instances: Annotated[int, Field(ge=1, le=10_000)] = 30
    mutation: Literal["chapter3", "chapter4"] = "chapter4"
    crossover_rate: Annotated[float, Field(ge=0, le=1)] = 0.7
    mutation_rate: Annotated[float, Field(ge=0, le=1)] = 0.3
    elite_size: Annotated[int, Field(ge=0, le=1000)] = 3
    init_max_depth: Annotated[int, Field(ge=2, le=17)] = 6
