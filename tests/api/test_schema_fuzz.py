"""schemathesis over every operation of /openapi.json, against a real stack with no
workers: runs are created, paused, cancelled and deleted but never evaluated, so the
answers do not depend on timing.

- Stateless, every operation but GET /api/events: the schema's examples, schemathesis'
  coverage cases (boundaries, wrong types, undeclared methods) and EXAMPLES generated
  cases each, valid and invalid. The event stream is left out because it is endless by
  design: a generated GET of it never completes (tests/api/test_events.py covers it).
- Stateful: schemathesis' state machine follows the schema's OpenAPI links (POST
  /api/runs → the run's own operations, pause → resume/cancel, cancel → delete, POST
  .../validations → its GET, GET /api/experiments/{name} → POST /api/runs with that
  template as the body, ...), STATEFUL scenarios of up to STEPS calls.

Every check schemathesis has runs on every response (``schemathesis.checks``, all of them:
no 5xx, no status code the schema does not list, body, headers and content type as
documented, a 405 whose Allow lists the schema's methods for undeclared methods, data the
schema refuses refused, data it accepts accepted, a created resource available, a
deleted one gone). Accepted data may still break a rule between fields that no JSON
schema states (a run's budget, an elite leaving no room, a campaign's levels, comparisons
and cells): only a 422 whose every problem names one of those rules (RELATIONS) passes
for schema-valid data. A run a case creates is cancelled and deleted (see CAPS for what a
created run may cost). Cases come from PLUMEFORGE_FUZZ_SEED (fixed by default, so CI runs
the same ones); another seed: ``PLUMEFORGE_FUZZ_SEED=7 .venv/bin/pytest
tests/api/test_schema_fuzz.py``; PLUMEFORGE_FUZZ_TALLY=1 also prints every operation's
status counts and time. Marked slow: a few minutes.
"""

from __future__ import annotations

import contextlib
import os
from collections import Counter, defaultdict
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from types import SimpleNamespace
from typing import Any

import httpx
import pytest
import requests
import schemathesis
from hypothesis import HealthCheck, Phase, seed, settings
from schemathesis.specs.openapi.checks import positive_data_acceptance

from services.api import Settings, create_app
from tests.api.stack import Stack, running_stack

pytestmark = pytest.mark.slow

SEED = int(os.environ.get("PLUMEFORGE_FUZZ_SEED", "20270311"))
EXAMPLES, STATEFUL, STEPS = 120, 45, 8  # sized to the suite's 10-minute budget
# 422 types of rules between fields that no JSON schema states (services/api/_schema_rules.py)
RELATIONS = {"POST /api/runs": {"run_too_large", "no_room_for_variation"},
             "POST /api/campaigns": {"campaign_rules", "campaign_too_large",
                                     "run_too_large", "no_room_for_variation"}}


@schemathesis.check
def positive_data_acceptance_but_relations(ctx: Any, response: schemathesis.Response,
                                           case: schemathesis.Case) -> bool | None:
    """schemathesis' positive_data_acceptance, but for a 422 whose every problem is one of
    the operation's RELATIONS."""
    relations = RELATIONS.get(case.operation.label, set())
    if response.status_code == 422 and relations:
        with contextlib.suppress(ValueError, KeyError, TypeError):
            if all(p["type"] in relations for p in response.json()["detail"]):
                return None
    return positive_data_acceptance(ctx, response, case)


CONFIG = {"seed": SEED, "request-timeout": 60,
          "generation": {"mode": "all", "database": "none"},
          # the schema's own links only (no inferred ones)
          "phases": {"stateful": {"inference": {"algorithms": []}}},
          # every check, positive_data_acceptance as positive_data_acceptance_but_relations
          "checks": {"enabled": True, "positive_data_acceptance": {"enabled": False}}}
TALLY: Counter[str] = Counter()  # requests by operation and phase, statuses
SECONDS: dict[str, float] = defaultdict(float)  # time answering, by operation


@pytest.fixture(scope="module")
def fuzzed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    # an accepted campaign starts one run at once (nothing is evaluated) until it is
    # cancelled; campaigns of at most 6 trials are accepted (the schema's example is one),
    # a larger one is a 422 campaign_too_large (a product no schema states): every trial
    # accepted would cost a run
    with running_stack(tmp_path_factory.mktemp("fuzz"), workers=0,
                       env={"PLUMEFORGE_CAMPAIGN_CONCURRENCY": "1",
                            "PLUMEFORGE_MAX_CAMPAIGN_RUNS": "6"}) as s:
        yield s
        CANCELS.shutdown(wait=True)


def _served_schema() -> dict[str, Any]:
    """/openapi.json as `up` serves it, from the same code in-process: pytest parametrizes
    the operations when it collects, before a stack runs (test_the_schema_is_the_served_one
    compares it with the stack's)."""
    stub = SimpleNamespace(store=None)  # the schema does not depend on the coordinator
    spec: dict[str, Any] = create_app(Settings(), stub).openapi()  # type: ignore[arg-type]
    return spec


SPEC = _served_schema()
schema = schemathesis.openapi.from_dict(SPEC, config=schemathesis.Config.from_dict(
    CONFIG)).exclude(path="/api/events")
# An accepted run really starts, and its loop's CPU grows with the trees it first builds:
# the default 500 trees of depth ≤ 6 take ~0.6 s; 100,000 trees ~19 s; 100 trees of depth
# 17 ~11 s. So a fuzzed run, and every cell of a fuzzed campaign, asks for at most these
# (their defaults, 500 and 6, included), in every phase; values outside the schema's
# bounds go as generated.
CAPS = {"population": (100, 500, 100_000), "init_max_depth": (8, 6, 17)}  # cap, default, max


def _capped(fields: Any, defaults: bool) -> Any:
    """Experiment fields with CAPS applied (to the defaults too, when `defaults`)."""
    if not isinstance(fields, dict):
        return fields
    out = dict(fields)
    for field, (cap, default, most) in CAPS.items():
        value = out.get(field, default if defaults else None)
        if type(value) is int and cap < value <= most:
            out[field] = cap
    return out


def _modest_campaign(body: dict[str, Any]) -> dict[str, Any]:
    """CAPS on every cell: in the base, the set (which every cell starts from), each
    overlay and transfer, and a list factor's levels."""
    out = {**body, "set": _capped(body.get("set", {}), defaults=True)}
    if isinstance(out.get("base"), dict):
        out["base"] = _capped(out["base"], defaults=True)
    if isinstance(out.get("factors"), dict):
        out["factors"] = {
            factor: ({label: _capped(o, defaults=False) for label, o in levels.items()}
                     if isinstance(levels, dict) else
                     [_capped({factor: v}, defaults=False)[factor] for v in levels]
                     if isinstance(levels, list) and factor in CAPS else levels)
            for factor, levels in out["factors"].items()}
    if isinstance(out.get("transfers"), dict):
        out["transfers"] = {
            factor: {label: {**t, "set": _capped(t.get("set", {}), defaults=False)}
                     if isinstance(t, dict) else t for label, t in transfers.items()}
            if isinstance(transfers, dict) else transfers
            for factor, transfers in out["transfers"].items()}
    return out


def _modest(case: schemathesis.Case) -> None:
    if not isinstance(case.body, dict):
        return
    if case.operation.label == "POST /api/runs":
        case.body = _capped(case.body, defaults=True)
    elif case.operation.label == "POST /api/campaigns":
        case.body = _modest_campaign(case.body)


CANCELS = ThreadPoolExecutor(1, thread_name_prefix="fuzz-cancel")
SESSION = requests.Session()  # schemathesis' transport; one keep-alive connection


def _cancel(stack: Stack, run_id: str) -> None:
    with contextlib.suppress(httpx.HTTPError), httpx.Client(base_url=stack.url,
                                                           timeout=120) as c:
        c.post(f"/api/runs/{run_id}/cancel")
        c.delete(f"/api/runs/{run_id}")


def _cancel_campaign(stack: Stack, campaign_id: str) -> None:
    with contextlib.suppress(httpx.HTTPError), httpx.Client(base_url=stack.url,
                                                           timeout=120) as c:
        c.post(f"/api/campaigns/{campaign_id}/cancel")


def _stop(stack: Stack, case: schemathesis.Case, response: schemathesis.Response) -> None:
    """Cancel (and delete) a run or campaign the fuzzing created, so they do not pile up
    (their loops cost CPU, and every list grows). A run on a thread: a cancel returns once
    the loops have stopped, which takes a while, and whatever a later request finds of them
    (409, 404, ...) is documented. A campaign at once: most generated campaigns are
    accepted, and each starts a run of its own as soon as it is; cancelled on a thread,
    they came faster than they went."""
    if response.status_code != 201:
        return
    if case.operation.label == "POST /api/runs":
        CANCELS.submit(_cancel, stack, response.json()["run_id"])
    elif case.operation.label == "POST /api/campaigns":
        _cancel_campaign(stack, response.json()["campaign_id"])


def _count(case: schemathesis.Case, response: schemathesis.Response, phase: str) -> None:
    status = response.status_code
    SECONDS[case.operation.label] += response.elapsed
    TALLY[phase] += 1
    TALLY[f"{phase} {case.operation.label}"] += 1
    TALLY[f"{phase} {case.operation.label} → {status}"] += 1
    TALLY[f"status {status}"] += 1


def test_the_schema_is_the_served_one(fuzzed: Stack) -> None:
    assert httpx.get(f"{fuzzed.url}/openapi.json", timeout=60).json() == SPEC


@schema.parametrize()
@settings(max_examples=EXAMPLES, deadline=None, database=None,
          suppress_health_check=list(HealthCheck))
def test_every_operation(case: schemathesis.Case, fuzzed: Stack) -> None:
    _modest(case)
    response = case.call_and_validate(base_url=fuzzed.url, session=SESSION)
    _count(case, response, "stateless")
    _stop(fuzzed, case, response)


def test_links_statefully(fuzzed: Stack, capsys: pytest.CaptureFixture[str]) -> None:
    created: list[str] = []
    campaigns: list[str] = []

    class Workflow(schema.as_state_machine()):  # type: ignore[misc]
        rule_order_seed = SEED

        def before_call(self, case: schemathesis.Case) -> None:
            super().before_call(case)
            _modest(case)

        def get_call_kwargs(self, case: schemathesis.Case) -> dict[str, Any]:
            return {"base_url": fuzzed.url, "session": SESSION}

        def after_call(self, response: schemathesis.Response, case: schemathesis.Case) -> None:
            super().after_call(response, case)
            _count(case, response, "stateful")
            if case.operation.label == "POST /api/runs" and response.status_code == 201:
                created.append(response.json()["run_id"])
            if case.operation.label == "POST /api/campaigns" and response.status_code == 201:
                campaigns.append(response.json()["campaign_id"])

        def teardown(self) -> None:
            """A scenario's runs and campaigns go with it, before the next scenario starts:
            what a step finds of them must not depend on how fast a cancel was."""
            for campaign_id in campaigns:
                _cancel_campaign(fuzzed, campaign_id)
            for run_id in created:
                _cancel(fuzzed, run_id)
            created.clear()
            campaigns.clear()
            super().teardown()

    CANCELS.submit(lambda: None).result()  # the stateless runs are gone too
    seed(SEED)(Workflow)
    Workflow.run(settings=settings(max_examples=STATEFUL, stateful_step_count=STEPS,
                                   deadline=None, database=None, phases=[Phase.generate],
                                   suppress_health_check=list(HealthCheck)))
    stateless = {k: n for k, n in TALLY.items() if k.startswith("stateless ") and "→" not in k}
    report = (f"schemathesis, seed {SEED}: {TALLY['stateless']} stateless requests over "
              f"{len(stateless)} operations (fewest {min(stateless.values(), default=0)}), "
              f"{TALLY['stateful']} stateful calls; statuses "
              f"{dict(sorted((k, n) for k, n in TALLY.items() if k.startswith('status')))}")
    with capsys.disabled():
        print(f"\n{report}")
        if os.environ.get("PLUMEFORGE_FUZZ_TALLY"):  # every operation → status count
            print("\n".join(f"{n:6d} {k}" for k, n in sorted(TALLY.items()) if "→" in k))
            slowest = sorted(SECONDS.items(), key=lambda kt: -kt[1])
            print("\n".join(f"{t:6.1f} s {k}" for k, t in slowest))
    assert TALLY["stateful"] >= STATEFUL * 2, report
    # links were followed with the ids they carry: operations on a created run succeeded
    followed = {k for k, n in TALLY.items() if k.startswith("stateful ") and "{run_id}" in k
                and k.endswith(("→ 200", "→ 202", "→ 204"))}
    assert TALLY["stateful POST /api/runs → 201"] and len(followed) >= 3, sorted(followed)
    assert not [k for k in TALLY if k.startswith("status 5")], report
