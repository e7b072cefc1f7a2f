"""The coordinator: runs, the pull queue over Zenoh, and the store it alone writes."""

from services.coordinator._coordinator import Coordinator, CoordinatorError
from services.coordinator._dispatcher import Dispatcher, Job, PendingQuery
from services.coordinator._runloop import JobSizing, RunLoop

__all__ = ["Coordinator", "CoordinatorError", "Dispatcher", "Job", "JobSizing", "PendingQuery",
           "RunLoop"]
