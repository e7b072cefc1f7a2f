"""Evaluating and validating controllers on a scenario (thesis 4.1, 4.2.1, 5).

Seeds. A run with seed s evolves on instance s mod `instance_pool` of its
environment: each trial of the thesis has one instance, whose source stays
fixed for all of that trial's evaluations. Evaluation e (the corner alternates
with e's parity) draws its start poses and its motion noise from one seed
tuple: (s, e) when the scenario's `start_poses` is "per_trial" (the thesis's
instance "differing in the initial pose of the robot", 4.2.1.2: the same
controller then scores the same fitness in every generation), or
(s, g, i, e) for individual i of generation g when it is "per_evaluation".
Nothing depends on which process evaluates what, so a run gives the same
numbers on 1 worker or 20.

Validation runs a controller once on each of instances 0..n−1 (the
scenario's "30 instances"), evaluation k on instance k, with poses and noise
from fixed validation seeds, and a team succeeding when any robot arrives.
Its success rate comes with the Wilson 95% interval of k successes in n
instances: on 10 instances, 8 successes are 80% (49–94%).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from scipy.spatial.distance import pdist

from common.config import EnvironmentConfig
from common.controllers._compile import CompiledController
from common.controllers._episode import EpisodeResult, run_episode
from common.controllers._fitness import FitnessName, TeamRule, fitness_of_terms, fitness_terms
from common.sim import cached_instance, episode_start

__all__ = [
    "VALIDATION_TAG",
    "EvaluationOutcome",
    "Scenario",
    "ValidationResult",
    "evaluate",
    "outcome_error",
    "validate",
]

VALIDATION_TAG = 0x5EED_7A11


@dataclass(frozen=True)
class Scenario:
    """Environment × start region × team size, and how evaluations are scored."""

    environment: EnvironmentConfig
    start: str = "corner"
    robots: int = 1
    fitness: FitnessName = "F2"
    evaluations: int = 3
    instance_pool: int = 30
    start_poses: Literal["per_trial", "per_evaluation"] = "per_trial"

    def evaluation_seed(self, run_seed: int, generation: int, individual: int,
                        evaluation: int) -> tuple[int, ...]:
        """The seed tuple of an evaluation's start poses and motion noise."""
        if self.start_poses == "per_trial":
            return (run_seed, evaluation)
        return (run_seed, generation, individual, evaluation)

    def __post_init__(self) -> None:
        if self.start not in self.environment.start_regions:
            raise ValueError(f"start {self.start!r} is not a start region of "
                             f"{self.environment.name!r}; allowed: "
                             f"{sorted(self.environment.start_regions)}")
        if self.robots < 1 or self.evaluations < 1 or self.instance_pool < 1:
            raise ValueError("robots, evaluations and instance_pool must be >= 1")


@dataclass(frozen=True)
class EvaluationOutcome:
    """Mean fitness over the evaluations and each evaluation's metrics."""

    fitness: float
    metrics: list[dict[str, float]] = field(default_factory=list)


def _scored(res: EpisodeResult, scenario: Scenario, rule: TeamRule) -> dict[str, float]:
    """One episode's metrics, its fitness first (the fitness terms computed once)."""
    terms = fitness_terms(res, scenario.environment, rule)
    out = {"fitness": fitness_of_terms(terms, scenario.fitness),
           "success": float(res.success_all if rule == "all" else res.success_any),
           "time_s": res.search_time_s(rule),
           "distance_m": res.mean_final_distance_m}
    out.update(terms)
    return out


def evaluate(ctl: CompiledController, scenario: Scenario, run_seed: int, generation: int,
             individual: int) -> EvaluationOutcome:
    """Fitness of one individual: the mean over `scenario.evaluations` episodes."""
    env = scenario.environment
    instance = cached_instance(env, run_seed % scenario.instance_pool)
    values, metrics = [], []
    for e in range(scenario.evaluations):
        poses, seed = episode_start(env, scenario.start, e, scenario.robots,
                                    scenario.evaluation_seed(run_seed, generation, individual,
                                                             e), instance.world)
        res = run_episode(ctl, instance, poses, seed)
        metrics.append(_scored(res, scenario, "all"))
        values.append(metrics[-1]["fitness"])
    return EvaluationOutcome(float(np.mean(values)), metrics)


def outcome_error(scenario: Scenario, fitness: float, metrics: list[dict[str, float]]) -> str:
    """Why (`fitness`, `metrics`) cannot be what :func:`evaluate` gives on `scenario` ("" if
    it can): one metric row per evaluation, each with exactly the keys :func:`_scored`
    writes, its fitness that of its own terms, and `fitness` their mean, all recomputed
    with the operations `evaluate` uses, so an honest result matches bit for bit.

    A worker that changes a fitness without changing the metrics it comes from is
    caught by this on every result (services/coordinator/_verify.py).
    """
    if len(metrics) != scenario.evaluations:
        return f"{len(metrics)} metric rows for {scenario.evaluations} evaluations"
    for e, row in enumerate(metrics):
        if row.keys() != _METRIC_KEYS:
            return f"metric row {e} has keys {sorted(row)[:8]}, not {sorted(_METRIC_KEYS)}"
        of_terms = fitness_of_terms(row, scenario.fitness)
        if row["fitness"] != of_terms:
            return (f"evaluation {e}: fitness {row['fitness']!r} is not {scenario.fitness} "
                    f"of its terms ({of_terms!r})")
    mean = float(np.mean([row["fitness"] for row in metrics]))
    if fitness != mean:
        return f"fitness {fitness!r} is not the mean of its evaluations' ({mean!r})"
    return ""


_METRIC_KEYS = frozenset({"fitness", "success", "time_s", "distance_m", "d_over_D", "t_over_T",
                          "tp_over_t", "u", "l"})


def wilson_interval(successes: int, n: int) -> tuple[float | None, float | None]:
    """The Wilson 95% interval of a success rate (statsmodels; None, None when n = 0)."""
    if n == 0:
        return None, None
    from statsmodels.stats.proportion import proportion_confint  # slow import: validations only

    low, high = proportion_confint(successes, n, alpha=0.05, method="wilson")
    return max(0.0, float(low)), min(1.0, float(high))


@dataclass(frozen=True)
class ValidationResult:
    """Validation of one controller on n instances of its scenario."""

    success_rate: float
    durations_s: list[float]  # of the successful searches
    diversity_m: float  # mean pairwise Euclidean distance between the trajectories
    episodes: list[dict[str, float]]
    trajectories: list[np.ndarray] | None = None

    def summary(self) -> dict[str, Any]:
        """The figures, with the success rate's Wilson 95% interval over the n instances."""
        d = np.array(self.durations_s)
        n = len(self.episodes)
        successes = int(sum(e["success"] for e in self.episodes))
        low, high = wilson_interval(successes, n)
        return {"success_rate": self.success_rate, "instances": n, "successes": successes,
                "success_ci_low": low, "success_ci_high": high,
                "median_duration_s": float(np.median(d)) if d.size else None,
                "mean_duration_s": float(d.mean()) if d.size else None,
                "diversity_m": self.diversity_m}

    def record(self) -> dict[str, Any]:
        """What is kept of a validation (run loop, API): the summary, every duration and
        every episode's metrics."""
        return {**self.summary(), "durations_s": self.durations_s, "episodes": self.episodes}


def validate(ctl: CompiledController, scenario: Scenario, instances: int = 30,
             keep_trajectories: bool = False) -> ValidationResult:
    """Re-evaluate on instances 0..instances−1; a team succeeds when any robot arrives."""
    env = scenario.environment
    episodes, trajs, durations = [], [], []
    for k in range(instances):
        instance = cached_instance(env, k)
        poses, seed = episode_start(env, scenario.start, k, scenario.robots,
                                    (VALIDATION_TAG, k), instance.world)
        res = run_episode(ctl, instance, poses, seed, stop_on_first=True, record=True)
        episodes.append(_scored(res, scenario, "any"))
        if res.success_any:
            durations.append(res.search_time_s("any"))
        assert res.trajectory is not None
        trajs.append(res.trajectory)
    flat = np.stack([t[:, :, :2].reshape(-1) for t in trajs]).astype(np.float64)
    diversity = float(pdist(flat).mean()) if len(trajs) > 1 else 0.0
    return ValidationResult(
        success_rate=float(np.mean([e["success"] for e in episodes])),
        durations_s=durations, diversity_m=diversity, episodes=episodes,
        trajectories=trajs if keep_trajectories else None)


