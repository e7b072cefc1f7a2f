"""The service layer of /api/campaigns: campaigns checked before they start, then read.

A campaign is refused (422, naming the field) when its body is
(services.api._campaign_body: its config, size, base, names and cells), or when one of
its cells would be refused as a run (budget, scenario, engine: RunService.check), so
nothing starts that cannot finish.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

from common.campaign import (
    analyse_campaign,
    rows_csv,
    write_campaign_report,
)
from services.api._campaign_body import parsed_campaign
from services.api._errors import ConflictError, InvalidError, NotFoundError
from services.api._service import RunService
from services.campaigns import CampaignManager, RemoteCampaigns
from services.store import CAMPAIGN_STATUSES, CampaignRecord, StoreError

__all__ = ["CampaignService"]


class CampaignService:
    """Create, list, cancel and read campaigns over one CampaignManager."""

    def __init__(self, runs: RunService, manager: CampaignManager | RemoteCampaigns,
                 max_runs: int) -> None:
        self.runs = runs
        self.manager = manager
        self.store = manager.store
        self.max_runs = max_runs

    def create(self, body: Any) -> CampaignRecord:
        config, cells = parsed_campaign(body, self.runs.configs, self.max_runs)
        for cell in cells:
            try:
                self.runs.check(cell.experiment)
            except InvalidError as err:
                problem = err.errors[0]
                problem["msg"] = f"cell {cell.index} ({cell.label}): {err}"
                if problem["type"] not in ("run_too_large", "no_room_for_variation"):
                    problem["type"] = "campaign_rules"
                raise
        return self.manager.submit(config.frozen(self.runs.configs))

    def list_campaigns(self, status: str | None) -> list[CampaignRecord]:
        if status is not None and status not in CAMPAIGN_STATUSES:
            raise InvalidError(f"unknown status; allowed: {', '.join(CAMPAIGN_STATUSES)}",
                               ["query", "status"], status)
        return self.store.list_campaigns(status)

    def get(self, campaign_id: str) -> CampaignRecord:
        try:
            return self.store.get_campaign(campaign_id)
        except StoreError:
            raise NotFoundError(f"unknown campaign {campaign_id!r}", ["path", "campaign_id"],
                                campaign_id) from None

    def out(self, record: CampaignRecord) -> dict[str, Any]:
        """A campaign as the API shows it: the record and its progress."""
        return {"campaign_id": record.campaign_id, "name": record.name,
                "status": record.status, "message": record.message,
                "created_at": record.created_at, "updated_at": record.updated_at,
                "config": record.config, "progress": self.manager.progress(record.campaign_id)}

    def cancel(self, campaign_id: str) -> CampaignRecord:
        if self.get(campaign_id).status != "running":
            raise ConflictError(f"campaign {campaign_id} is {self.get(campaign_id).status}, "
                                "not running", ["path", "campaign_id"], campaign_id)
        self.manager.cancel(campaign_id)
        return self.get(campaign_id)

    def rows(self, campaign_id: str) -> list[dict[str, Any]]:
        self.get(campaign_id)
        return self.manager.rows(campaign_id)

    def stats(self, campaign_id: str) -> list[dict[str, Any]]:
        """The campaign's comparisons over the trials finished so far."""
        rows = self.rows(campaign_id)
        return [a.to_dict() for a in analyse_campaign(self.manager.config(campaign_id), rows)]

    def results_csv(self, campaign_id: str) -> str:
        return rows_csv(self.rows(campaign_id))

    def report_html(self, campaign_id: str) -> str:
        """The report page (figures inline) of the trials finished so far."""
        rows = self.rows(campaign_id)
        with tempfile.TemporaryDirectory(prefix="plumeforge-report-") as tmp:
            written = write_campaign_report(self.manager.config(campaign_id), rows, Path(tmp))
            return written["report.html"].read_text(encoding="utf-8")
