"""What /openapi.json says of the bodies beyond their models: the names the server finds, and
the rules between fields that a JSON schema can state.

The models take any name for `method`, `environment`, `start`, a `params_file` or a
campaign's `base`, and the service checks it; here the schema lists the allowed ones
(registered methods, bundled environments and their starts, the Infotaxis parameters
files and experiments the server's ConfigSource finds). Rules between fields, as anyOf:
- `infotaxis`: df, r, tau all given, or none (then a params_file, if any, is a name the
  server finds);
- method gpi needs df, r, tau or a params_file.
A campaign's body (a mapping the service validates itself) gets the campaign config's
schema, with `base` one of the experiment names or an experiment, and `set`, the overlays
and a transfer's `set` the experiment's fields. What no JSON schema states stays the
service's (a 422 of its own type): a run's budget (population × generations × evaluations,
``run_too_large``), an elite that leaves no room for variation
(``no_room_for_variation``), and a campaign's rules between its parts (factors, levels,
comparisons, transfers, the cells they make: ``campaign_inconsistent``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from fastapi import FastAPI

from common.config import ConfigSource, environment_names, load_environment

__all__ = ["install_schema_rules"]

Schema = dict[str, Any]
REF = "#/components/schemas/{model}"


def install_schema_rules(app: FastAPI, configs: ConfigSource) -> None:
    """``app.openapi()`` with the rules (built once, as FastAPI's own)."""
    plain: Callable[[], Schema] = app.openapi

    def openapi() -> Schema:
        if app.openapi_schema is None:
            _refine(plain(), configs)  # plain() keeps it in app.openapi_schema
        assert app.openapi_schema is not None
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]


def _refine(spec: Schema, configs: ConfigSource) -> None:
    from common.evolution import METHODS

    components: Schema = spec["components"]["schemas"]
    experiment, infotaxis = components["ExperimentIn"], components["InfotaxisIn"]
    props = experiment["properties"]
    methods = list(METHODS)
    starts = {name: sorted(load_environment(name).start_regions)
              for name in environment_names()}
    props["method"]["enum"] = methods
    props["environment"]["enum"] = list(starts)
    props["start"]["enum"] = sorted({s for names in starts.values() for s in names})
    if len({tuple(s) for s in starts.values()}) > 1:  # starts differ: each environment's
        experiment["allOf"] = [{"anyOf": [
            {"properties": {"environment": {"const": name}, "start": {"enum": names}}}
            for name, names in starts.items()]}]
    params = configs.names("infotaxis", ".json")
    numbers = {k: {"type": "number", "exclusiveMinimum": 0} for k in ("df", "r", "tau")}
    infotaxis["anyOf"] = [
        {"properties": {**{k: {"type": "null"} for k in numbers},
                        "params_file": {"anyOf": [{"type": "null"}, {"enum": params}]}}},
        {"required": list(numbers), "properties": numbers}]
    experiment["anyOf"] = [
        {"properties": {"method": {"enum": [m for m in methods if m != "gpi"]}}},
        {"required": ["method", "infotaxis"], "properties": {
            "method": {"const": "gpi"},
            "infotaxis": {"anyOf": [{"required": list(numbers), "properties": numbers},
                                    {"required": ["params_file"],
                                     "properties": {"params_file": {"enum": params}}}]}}}]
    _campaign_body(spec, components, configs)


def _campaign_body(spec: Schema, components: Schema, configs: ConfigSource) -> None:
    """POST /api/campaigns's body: the campaign config's schema, refined."""
    from common.campaign import CampaignConfig

    schema = CampaignConfig.model_json_schema(ref_template=REF)
    for name, sub in schema.pop("$defs", {}).items():
        components[f"Campaign{name}"] = _renamed_refs(sub)
    schema = _renamed_refs(schema)
    # what a campaign sets of an experiment's fields: their names; each value is checked
    # by the service, as the field's own or in its cell (a string may be a template to
    # fill, "ei_{environment}_{start}"; stated field by field, the schema's coverage
    # cases were ~10^4)
    names = [k for k in components["ExperimentIn"]["properties"] if k not in ("name", "seed")]
    overlay = {"type": "object", "propertyNames": {"enum": names}}
    props = schema["properties"]
    props["base"] = {"anyOf": [{"type": "string", "enum": configs.names("experiments",
                                                                        ".yaml")},
                               {"$ref": REF.format(model="ExperimentIn")}],
                     "default": "quick", "description": "an experiment: a name the server "
                     "finds (bundled, or in a config dir), or the experiment itself"}
    props["set"] = {**overlay, "description": "fields every cell changes in the base"}
    # a list's values are the named field's (a rule between a key and its values, left to
    # the service: stated per field, its coverage cases were ~10^4)
    props["factors"] = {
        "type": "object", "minProperties": 1,
        "description": "a factor: a list of values of the experiment field it is named "
        "after, or named overlays of experiment fields ({label: {field: value}})",
        "additionalProperties": {"anyOf": [
            {"type": "array", "minItems": 1, "uniqueItems": True,
             "items": {"type": ["string", "integer", "number", "boolean"]}},
            {"type": "object", "minProperties": 1, "additionalProperties": overlay}]}}
    transfer = components["CampaignTransfer"]
    transfer["properties"]["set"] = overlay
    components["CampaignConfig"] = schema
    body = spec["paths"]["/api/campaigns"]["post"]["requestBody"]["content"]
    body["application/json"]["schema"] = {"$ref": REF.format(model="CampaignConfig")}


def _renamed_refs(schema: Any) -> Any:
    """A campaign schema whose $refs name the components as _campaign_body stores them."""
    if isinstance(schema, dict):
        return {k: (v.replace("/schemas/", "/schemas/Campaign") if k == "$ref" else
                    _renamed_refs(v)) for k, v in schema.items()}
    if isinstance(schema, list):
        return [_renamed_refs(v) for v in schema]
    return schema
