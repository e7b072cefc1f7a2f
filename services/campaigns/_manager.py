"""Campaigns on a coordinator: each one a thread that keeps its trials' runs going.

The runs are submitted trial-major (trial 0 of every cell, then trial 1, ...), so a
campaign stopped half-way has paired data for its first trials; at most `concurrency`
runs are live at once, which keeps the worker pool busy across generation boundaries
(one run's jobs fill the gaps while another commits) without holding hundreds of
populations in memory. `plumeforge up` follows campaigns this way, and so does
`campaign run --local` (:func:`run_campaign`, on a memory store).

A campaign's record and the link of each run to its (cell, trial) are in the store,
so a coordinator started after a crash re-attaches every unfinished campaign: the
coordinator resumes the runs themselves, and the campaign's thread submits the
trials not yet submitted. A run submitted just before a crash, but not yet linked,
is adopted by its name (``CAMPAIGN_ID/CAMPAIGN-cCELL-sSEED``) instead of being evolved
twice.

A cancel is atomic with respect to the submissions: a run is submitted and linked under
its campaign's lock, after the campaign was read "running" under that lock, and the
cancel takes the same lock to mark the campaign cancelled and list its runs. So every
run submitted before the cancel is in that list and cancelled, and none comes after.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
import uuid
from collections.abc import Callable, Iterable
from typing import Any

from common.campaign import CampaignCell, CampaignConfig
from common.config import LOCAL_CONFIGS, ConfigSource
from services.campaigns._runner import (
    CampaignProgress,
    Row,
    transfer_row,
    transfers_of,
    trial_row,
)
from services.coordinator import CoordinatorApi, CoordinatorError
from services.store import FINISHED_STATUSES, CampaignRecord, CampaignRunRecord, StoreError

__all__ = ["CampaignManager", "run_campaign"]

log = logging.getLogger("plumeforge.campaigns")

_LIVE = ("queued", "running")


class CampaignManager:
    """Submit, follow, cancel and read campaigns over one coordinator."""

    def __init__(self, coordinator: CoordinatorApi, concurrency: int = 4,
                 on_event: Callable[[str, dict[str, Any]], None] | None = None,
                 configs: ConfigSource | None = None) -> None:
        """`configs` finds the names a campaign gives (its base, each cell's params_file):
        by default names only, of the bundled configs, as for a campaign that came over the
        API (`plumeforge up` adds its --config-dir directories; `campaign run --local`
        passes LOCAL_CONFIGS, paths allowed)."""
        self.coordinator = coordinator
        self.configs = configs if configs is not None else ConfigSource.names_only()
        self.store = coordinator.store
        self.concurrency = max(1, concurrency)
        self._on_event = on_event  # default: the coordinator's event stream
        self._lock = threading.Lock()
        self._threads: dict[str, threading.Thread] = {}
        self._progress: dict[str, CampaignProgress] = {}
        self._rows: dict[str, Row] = {}  # run_id -> row, once its run is over (it stays so)
        self._submitting: dict[str, threading.Lock] = {}  # campaign -> submit vs cancel
        self._stop = threading.Event()
        self._started = False

    # -- lifecycle ------------------------------------------------------------------
    def start(self) -> list[str]:
        """Re-attach every campaign left running (call after the coordinator's start); a
        second call does nothing."""
        with self._lock:
            if self._started:
                return []
            self._started = True
        resumed = [c.campaign_id for c in self.store.list_campaigns("running")]
        for campaign_id in resumed:
            self._follow(campaign_id)
        return resumed

    def busy(self) -> bool:
        """Whether a campaign is still being followed (trials left to submit or finish)."""
        with self._lock:
            return any(t.is_alive() for t in self._threads.values())

    def close(self) -> None:
        """Stop following (the campaigns stay "running" for the next coordinator)."""
        self._stop.set()
        with self._lock:
            threads = list(self._threads.values())
        for thread in threads:
            thread.join(timeout=10)

    def submit(self, config: CampaignConfig) -> CampaignRecord:
        """Store the campaign (its base experiment written out) and start its trials."""
        now = time.time()
        frozen = config.frozen(self.configs).model_dump(mode="json")
        record = CampaignRecord(uuid.uuid4().hex[:12], config.name, frozen, "running", now,
                                now)
        self.store.create_campaign(record)
        self._follow(record.campaign_id)
        return record

    def cancel(self, campaign_id: str) -> None:
        """Stop submitting trials and cancel every run of the campaign not over yet (paused
        ones too: nothing of a cancelled campaign is left to resume)."""
        with self._gate(campaign_id):  # no submission of this campaign before or after
            self.store.set_campaign_status(campaign_id, "cancelled")
            links = self.store.list_campaign_runs(campaign_id)
        for link in links:
            if self.store.get_run(link.run_id).status not in FINISHED_STATUSES:
                with contextlib.suppress(CoordinatorError):  # it ended meanwhile
                    self.coordinator.cancel(link.run_id)
        self._event(campaign_id, "campaign_status", status="cancelled")

    def _gate(self, campaign_id: str) -> threading.Lock:
        """The campaign's lock, held to submit one of its runs or to cancel it."""
        with self._lock:
            return self._submitting.setdefault(campaign_id, threading.Lock())

    # -- reading ----------------------------------------------------------------------
    def config(self, campaign_id: str) -> CampaignConfig:
        return CampaignConfig.model_validate(self.store.get_campaign(campaign_id).config)

    def rows(self, campaign_id: str) -> list[Row]:
        """One row per submitted trial, in (trial, cell) order (metrics once finished)."""
        config = self.config(campaign_id)
        cells = config.cells(configs=self.configs)
        keyed = []
        for link in self.store.list_campaign_runs(campaign_id):
            for cell in [cells[link.cell], *transfers_of(cells, cells[link.cell])]:
                keyed.append(((link.trial, cell.index),
                              self._row(link.run_id, cell, link.trial, config)))
        return [row for _, row in sorted(keyed, key=lambda kr: kr[0])]

    def _row(self, run_id: str, cell: CampaignCell, trial: int, config: CampaignConfig) -> Row:
        """A trial's row (a transfer cell's from its source's run); kept once the run is
        over (reading a finished run's population back, or validating a transfer, costs
        tens of milliseconds or more, and a thesis campaign has hundreds)."""
        key = f"{run_id}/{cell.index}"
        with self._lock:
            if key in self._rows:
                return self._rows[key]
        if cell.source is None:
            row = trial_row(self.store, run_id, cell, trial, config)
        else:
            row = transfer_row(self.store, run_id, cell, trial, config)
        if row["status"] not in _LIVE:
            with self._lock:
                self._rows[key] = row
        return row

    def progress(self, campaign_id: str) -> dict[str, Any]:
        """Runs done of the total, evaluations per second and ETA (while followed here)."""
        config = self.config(campaign_id)
        total = config.size().runs
        links = self.store.list_campaign_runs(campaign_id)
        statuses = [self.store.get_run(link.run_id).status for link in links]
        done = sum(s not in _LIVE for s in statuses)
        with self._lock:
            followed = self._progress.get(campaign_id)
        return {"total": total, "submitted": len(links), "done": done,
                "running": sum(s in _LIVE for s in statuses),
                "failed": sum(s in ("failed", "cancelled") for s in statuses),
                "evaluations_per_s": None if followed is None else
                round(followed.evaluations_per_s, 2),
                "eta_s": None if followed is None or followed.eta_s is None else
                round(followed.eta_s, 1)}

    # -- the campaign's thread ----------------------------------------------------------
    def _follow(self, campaign_id: str) -> None:
        thread = threading.Thread(target=self._guarded, args=(campaign_id,),
                                  name=f"campaign-{campaign_id}", daemon=True)
        with self._lock:
            self._threads[campaign_id] = thread
        thread.start()

    def _guarded(self, campaign_id: str) -> None:
        try:
            self._drive(campaign_id)
        except Exception as err:  # a campaign's fault must not kill the service
            log.exception("campaign %s stopped", campaign_id)
            if not self._stop.is_set():
                self.store.set_campaign_status(campaign_id, "cancelled", f"error: {err}")

    def _drive(self, campaign_id: str) -> None:
        config = self.config(campaign_id)
        cells = config.cells(configs=self.configs)
        linked = {(link.cell, link.trial): link.run_id
                  for link in self.store.list_campaign_runs(campaign_id)}
        todo = [(cell, trial) for trial in range(config.trials) for cell in cells
                if cell.source is None and (cell.index, trial) not in linked]
        live = {run_id: (cells[c], t) for (c, t), run_id in linked.items()
                if self.store.get_run(run_id).status in _LIVE}
        progress = CampaignProgress(total=len(todo) + len(live))
        with self._lock:
            self._progress[campaign_id] = progress
        while (todo or live) and not self._stop.is_set():
            if self.store.get_campaign(campaign_id).status != "running":
                self._cancel_live(live)  # a trial this thread started as it was cancelled
                return
            while todo and len(live) < self.concurrency:
                cell, trial = todo[0]
                run_id = self._start_trial(campaign_id, config, cell, trial)
                if run_id is None:  # cancelled
                    return
                todo.pop(0)
                live[run_id] = (cell, trial)
            for run_id in [r for r in live if self.store.get_run(r).status not in _LIVE]:
                cell, trial = live.pop(run_id)
                self.coordinator.wait(run_id)
                row = self._row(run_id, cell, trial, config)
                progress.done += 1
                progress.evaluations += row["evaluations"]
                for done in [row] + [self._row(run_id, t, trial, config)
                                     for t in transfers_of(cells, cell)]:
                    self._event(campaign_id, "campaign_trial", row=done)
            time.sleep(0.2)
        if not self._stop.is_set() and not todo and not live:
            self.store.set_campaign_status(campaign_id, "finished")
            self._event(campaign_id, "campaign_status", status="finished")

    def _cancel_live(self, run_ids: Iterable[str]) -> None:
        """Cancel those of `run_ids` still queued or running: cancel() cancels the runs
        linked when it is called, and a trial started meanwhile is linked after."""
        for run_id in run_ids:
            if self.store.get_run(run_id).status in _LIVE:
                with contextlib.suppress(CoordinatorError):  # it ended meanwhile
                    self.coordinator.cancel(run_id)

    def _start_trial(self, campaign_id: str, config: CampaignConfig, cell: CampaignCell,
                     trial: int) -> str | None:
        """The trial's run: one of the same name left unlinked by a crash, else a new one;
        None if the campaign is no longer running. Checked, submitted and linked under the
        campaign's lock, so a cancel comes wholly before or wholly after."""
        exp = cell.trial(config, trial)
        name = f"{campaign_id}/{exp.name}"
        with self._gate(campaign_id):
            if self.store.get_campaign(campaign_id).status != "running":
                return None
            orphans = [r.run_id for r in self.store.list_runs(with_state=False)
                       if r.name == name and self.store.campaign_of_run(r.run_id) is None]
            run_id = orphans[0] if orphans else self.coordinator.submit(exp, name=name)
            try:
                self.store.add_campaign_run(CampaignRunRecord(campaign_id, cell.index, trial,
                                                              run_id))
            except StoreError:
                log.exception("campaign %s: linking run %s", campaign_id, run_id)
                with contextlib.suppress(CoordinatorError):  # not to be left going unlinked
                    self.coordinator.cancel(run_id)
                raise
        return run_id

    def _event(self, campaign_id: str, kind: str, **data: Any) -> None:
        publish = self._on_event or self.coordinator.publish
        publish(kind, {"campaign_id": campaign_id, **data})



def run_campaign(coordinator: CoordinatorApi, campaign: CampaignConfig, concurrency: int = 4,
                 on_progress: Callable[[dict[str, Any]], None] | None = None) -> list[Row]:
    """Run a whole campaign on `coordinator` and return its rows in (trial, cell) order;
    `on_progress` gets :meth:`CampaignManager.progress` every 0.2 s and at the end."""
    manager = CampaignManager(coordinator, concurrency, configs=LOCAL_CONFIGS)
    campaign_id = manager.submit(campaign).campaign_id
    try:
        while manager.busy():
            if on_progress is not None:
                on_progress(manager.progress(campaign_id))
            time.sleep(0.2)
        if on_progress is not None:
            on_progress(manager.progress(campaign_id))
        return manager.rows(campaign_id)
    finally:
        manager.close()
