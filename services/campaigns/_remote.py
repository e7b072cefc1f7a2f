"""The campaigns of another process (`plumeforge up`'s main one), seen from the API's.

Campaigns are followed where the coordinator is, so they go on whatever happens to the
API's process; its routes reach that :class:`CampaignManager` through
:class:`RemoteCampaigns`, and read the store themselves.
"""

from __future__ import annotations

from typing import Any

from common.campaign import CampaignConfig
from services.coordinator import RpcClient
from services.store import CampaignRecord, Store

__all__ = ["CAMPAIGN_CALLS", "RemoteCampaigns"]

# what a RemoteCampaigns may call in the coordinator's process
CAMPAIGN_CALLS = frozenset({"submit", "cancel", "config", "rows", "progress", "busy"})


class RemoteCampaigns:
    """The :class:`CampaignManager` methods the API uses, over `rpc`."""

    def __init__(self, rpc: RpcClient, store: Store) -> None:
        self.rpc = rpc
        self.store = store

    def _call(self, method: str, *args: Any) -> Any:
        return self.rpc.call("campaigns", method, *args)

    def start(self) -> list[str]:
        """Nothing to do: the manager in the coordinator's process follows them."""
        return []

    def close(self) -> None:
        """Nothing to do (the campaigns go on in the coordinator's process)."""

    def busy(self) -> bool:
        return bool(self._call("busy"))

    def submit(self, config: CampaignConfig) -> CampaignRecord:
        record: CampaignRecord = self._call("submit", config)
        return record

    def cancel(self, campaign_id: str) -> None:
        self._call("cancel", campaign_id)

    def config(self, campaign_id: str) -> CampaignConfig:
        config: CampaignConfig = self._call("config", campaign_id)
        return config

    def rows(self, campaign_id: str) -> list[dict[str, Any]]:
        rows: list[dict[str, Any]] = self._call("rows", campaign_id)
        return rows

    def progress(self, campaign_id: str) -> dict[str, Any]:
        progress: dict[str, Any] = self._call("progress", campaign_id)
        return progress
