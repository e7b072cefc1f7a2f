"""Campaigns on a coordinator: every trial of every cell as a run, and their results."""

from services.campaigns._manager import CampaignManager, run_campaign
from services.campaigns._remote import CAMPAIGN_CALLS, RemoteCampaigns
from services.campaigns._runner import CampaignProgress, evolved_runs, trial_row

__all__ = ["CAMPAIGN_CALLS", "CampaignManager", "CampaignProgress", "RemoteCampaigns",
           "evolved_runs", "run_campaign", "trial_row"]
