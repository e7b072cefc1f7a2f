"""Fitness functions F1, F2, F3 of thesis 4.2.1 (minimised).

For one evaluation, with D the arena's diagonal and T the time limit:

    F1 = d/D + t/T
    F2 = d/D + t/T + t_p/t
    F3 = d/D + t/T + t_p/t + u + l
    u  = 1 − Σ_{steps sensing} d_i·max(cos θ_u,i, 0) / (vΔt) / N_so
    l  = 1 − Σ_{steps not sensing} d_i·(max(cos θ_x,i, 0) + max(cos θ_d,i, 0)) / (2vΔt) / N_nso

The thesis prints u and l without the 1/N_so and 1/N_nso (equations after
4.3), which would let u and l fall without bound as episodes get longer;
they are normalised here so that both lie in [0, 1] (u = 0 when every
sensing step is a full-speed upwind move) and are 1 when there is no such
step. For a team, d and t_p are the robots' means, t is the search duration
by the team rule, and u, l pool the steps of all robots.
"""

from __future__ import annotations

from typing import Literal

from common.config import EnvironmentConfig
from common.controllers._episode import EpisodeResult

__all__ = ["FITNESS_NAMES", "FitnessName", "TeamRule", "episode_fitness", "fitness_of_terms",
           "fitness_terms"]

FitnessName = Literal["F1", "F2", "F3"]
TeamRule = Literal["all", "any"]
FITNESS_NAMES: tuple[FitnessName, ...] = ("F1", "F2", "F3")


def fitness_terms(res: EpisodeResult, config: EnvironmentConfig,
                  team_rule: TeamRule) -> dict[str, float]:
    """The terms d/D, t/T, t_p/t, u and l of one evaluation."""
    t = res.search_time_s(team_rule)
    step_m = config.robot.max_speed_mps * config.dt_s
    n_so = float(res.n_so.sum())
    n_nso = float(res.n_nso.sum())
    t_p = n_nso / res.n_nso.size * res.dt_s  # the robots' mean, as np.mean computes it
    u = 1.0 - float(res.up_s.sum()) / (step_m * n_so) if n_so else 1.0
    lost = float(res.cross_n.sum() + res.down_n.sum())
    l_term = 1.0 - lost / (2.0 * step_m * n_nso) if n_nso else 1.0
    return {
        "d_over_D": res.mean_final_distance_m / res.max_distance_m,
        "t_over_T": t / config.time_limit_s,
        "tp_over_t": t_p / t if t > 0 else 0.0,
        "u": u,
        "l": l_term,
    }


def episode_fitness(res: EpisodeResult, name: FitnessName, config: EnvironmentConfig,
                    team_rule: TeamRule = "all") -> float:
    """F1, F2 or F3 of one evaluation."""
    return fitness_of_terms(fitness_terms(res, config, team_rule), name)


def fitness_of_terms(k: dict[str, float], name: FitnessName) -> float:
    """F1, F2 or F3 from the terms :func:`fitness_terms` gives."""
    f = k["d_over_D"] + k["t_over_T"]
    if name == "F1":
        return f
    f += k["tp_over_t"]
    if name == "F2":
        return f
    if name == "F3":
        return f + k["u"] + k["l"]
    raise ValueError(f"fitness must be one of {FITNESS_NAMES}, got {name!r}")
