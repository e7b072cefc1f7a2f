"""A campaign's body checked before anything is built or started, each refusal a 422 of
one of three types:

- ``campaign_invalid``: what the body's JSON schema states (/openapi.json): a field's type
  or bound, a missing field, the base (an experiment's name the server finds, bundled or
  in a config dir, never a path; or an experiment as POST /api/runs takes it);
- ``campaign_too_large``: more trials than ``max_campaign_runs`` (cells × trials, transfer
  cells included), counted from the factors' level counts before any cell is built (a
  10 kB body can ask for 10^6 cells);
- ``campaign_rules``: what the service checks beyond the schema: each value a `set`, an
  overlay, a transfer or a list factor gives, for its field (every environment a bundled
  one, every start one of their regions, even where a later level replaces it), the
  rules between the parts (factors, levels, comparisons, transfers) and the cells they
  make (their params_file found by name, as POST /api/runs would find it).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

from pydantic import ValidationError

from common.campaign import CampaignCell, CampaignConfig
from common.config import (
    ConfigError,
    ConfigSource,
    environment_names,
    format_validation_error,
    load_environment,
)
from services.api._errors import InvalidError
from services.api._schemas import ExperimentIn

__all__ = ["parsed_campaign"]


def parsed_campaign(body: Any, configs: ConfigSource,
                    max_trials: int) -> tuple[CampaignConfig, list[CampaignCell]]:
    """The campaign and its cells (InvalidError otherwise); its size is checked before any
    cell is built, its names found by `configs`."""
    if not isinstance(body, dict):
        raise InvalidError("a campaign is a JSON object (docs/campaigns.md)", ["body"],
                           type(body).__name__, kind="type_error")
    try:
        config = CampaignConfig.model_validate(body)
    except ValidationError as err:
        raise InvalidError(format_validation_error(err, "body"), ["body"],
                           kind=_kind(err)) from None
    if isinstance(config.base, dict):  # as POST /api/runs would take it
        try:
            ExperimentIn.model_validate(config.base)
        except ValidationError as err:
            raise InvalidError(format_validation_error(err, "body.base"), ["body", "base"],
                               kind="campaign_invalid") from None
    size = config.size()
    if size.trial_count > max_trials:
        raise InvalidError(f"{size}, over the limit of {max_trials} (setting "
                           "max_campaign_runs, env PLUMEFORGE_MAX_CAMPAIGN_RUNS)", ["body"],
                           {"cells": size.cells, "trials": size.trials},
                           kind="campaign_too_large")
    try:
        base = config.base_experiment(configs)
    except ConfigError as err:
        raise InvalidError(str(err), ["body", "base"], kind="campaign_invalid") from None
    _check_scenarios(config)
    try:
        return config, config.cells(base, configs)
    except ConfigError as err:  # a cell: the base with its levels
        raise InvalidError(str(err), ["body"], kind="campaign_rules") from None


def _kind(err: ValidationError) -> str:
    """campaign_rules for the config's own checks (at its top level: each given value for
    its field, the factors, comparisons and transfers), campaign_invalid for a field's."""
    rules = all(e["type"] == "value_error" and not e["loc"] for e in err.errors())
    return "campaign_rules" if rules else "campaign_invalid"


def _given_scenarios(config: CampaignConfig) -> Iterator[tuple[str, str, Any]]:
    """(where, field, value) of every environment and start the campaign gives."""
    overlays: list[tuple[str, Mapping[str, Any]]] = [("set", config.set)]
    if isinstance(config.base, dict):
        overlays.append(("base", config.base))
    for factor, levels in config.factors.items():
        if isinstance(levels, dict):
            overlays += [(f"factors.{factor}.{label}", o) for label, o in levels.items()]
        elif factor in ("environment", "start"):
            yield from ((f"factors.{factor}", factor, value) for value in levels)
    for factor, transfers in config.transfers.items():
        overlays += [(f"transfers.{factor}.{label}.set", t.set) for label, t in transfers.items()]
    for where, overlay in overlays:
        for field in ("environment", "start"):
            if field in overlay:
                yield f"{where}.{field}", field, overlay[field]


def _check_scenarios(config: CampaignConfig) -> None:
    """Every environment a campaign gives is a bundled one's name (the workers build its
    instances from that name), every start one of their regions, even where a later level
    replaces it (a string to fill, ``{field}``, is checked in its cell)."""
    starts = {name: load_environment(name).start_regions for name in environment_names()}
    allowed = {"environment": sorted(starts),
               "start": sorted({s for regions in starts.values() for s in regions})}
    for where, field, value in _given_scenarios(config):
        if isinstance(value, str) and "{" in value:
            continue
        if value not in allowed[field]:
            raise InvalidError(f"{where} = {value!r}: not a bundled {field}; allowed: "
                               f"{', '.join(allowed[field])}", ["body"], value,
                               kind="campaign_rules")
