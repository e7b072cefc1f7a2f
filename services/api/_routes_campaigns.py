"""/api/campaigns: campaigns (cells × paired trials), their runs, statistics and report."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, Path, Request, Response

from services.api._campaigns import CampaignService
from services.api._openapi import CHANGING, READING, errors
from services.api._params import CampaignStatusFilter, empty_is_none

__all__ = ["router"]

router = APIRouter(prefix="/api/campaigns", tags=["campaigns"])
CampaignId = Annotated[str, Path(min_length=1, max_length=64, description="a campaign's id")]
SMALL_CAMPAIGN = {"name": "example", "base": "quick",
                  "set": {"population": 30, "generations": 3, "validation_instances": 5},
                  "factors": {"algorithm": ["g1", "sgp"]}, "trials": 3,
                  "compare": [{"factor": "algorithm"}]}


def _campaigns(request: Request) -> CampaignService:
    svc: CampaignService = request.app.state.campaigns
    return svc


@router.post("", status_code=201, responses=errors(*READING, 422))
def create_campaign(request: Request, campaign: Annotated[dict[str, Any], Body(
        description="a campaign config (docs/campaigns.md)",
        openapi_examples={"small": {"summary": "G1 vs SGP, 3 trials",
                                    "value": SMALL_CAMPAIGN}})]) -> dict[str, Any]:
    """Check and start a campaign; 201 with its id. 422 naming the field when the config,
    one of its cells, or its size (max_campaign_runs) is refused."""
    svc = _campaigns(request)
    return svc.out(svc.create(campaign))


@router.get("", responses=errors(422))
def list_campaigns(request: Request, status: CampaignStatusFilter = None
                   ) -> list[dict[str, Any]]:
    svc = _campaigns(request)
    return [svc.out(c) for c in svc.list_campaigns(empty_is_none(status))]


@router.get("/{campaign_id}", responses=errors(404, 422))
def get_campaign(request: Request, campaign_id: CampaignId) -> dict[str, Any]:
    """The campaign, its config and its progress (runs done of the total, ETA)."""
    svc = _campaigns(request)
    return svc.out(svc.get(campaign_id))


@router.post("/{campaign_id}/cancel", responses=errors(*CHANGING, 404, 409, 422))
def cancel_campaign(request: Request, campaign_id: CampaignId) -> dict[str, Any]:
    """Stop the campaign: no new trials; its live runs are cancelled. 409 unless running."""
    svc = _campaigns(request)
    return svc.out(svc.cancel(campaign_id))


@router.get("/{campaign_id}/runs", responses=errors(404, 422))
def campaign_runs(request: Request, campaign_id: CampaignId) -> list[dict[str, Any]]:
    """One row per submitted trial, by (trial, cell): its run and, once finished, its
    metrics (docs/campaigns.md)."""
    return _campaigns(request).rows(campaign_id)


@router.get("/{campaign_id}/stats", responses=errors(404, 422))
def campaign_stats(request: Request, campaign_id: CampaignId) -> list[dict[str, Any]]:
    """The campaign's comparisons over the trials finished so far."""
    return _campaigns(request).stats(campaign_id)


@router.get("/{campaign_id}/report",
            responses={**errors(404, 422), 200: {"content": {"text/html": {}}}})
def campaign_report(request: Request, campaign_id: CampaignId) -> Response:
    """The report page (boxplots inline, p-value tables) of the trials finished so far."""
    return Response(_campaigns(request).report_html(campaign_id),
                    media_type="text/html; charset=utf-8")


@router.get("/{campaign_id}/results.csv",
            responses={**errors(404, 422), 200: {"content": {"text/csv": {}}}})
def campaign_results_csv(request: Request, campaign_id: CampaignId) -> Response:
    """The per-trial rows as CSV."""
    return Response(_campaigns(request).results_csv(campaign_id),
                    media_type="text/csv; charset=utf-8")
