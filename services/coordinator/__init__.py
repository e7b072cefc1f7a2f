"""The coordinator: runs, the pull queue, its transports, and the store it alone writes."""

from services.coordinator._coordinator import Coordinator, CoordinatorError
from services.coordinator._dispatcher import Dispatcher, Job, PendingQuery
from services.coordinator._inprocess import InProcessLink, InProcessTransport
from services.coordinator._remote import (
    COORDINATOR_CALLS,
    STATUS_BEFORE,
    STORE_WRITES,
    CoordinatorApi,
    RemoteCoordinator,
)
from services.coordinator._rpc import RpcAddress, RpcClient, RpcError, RpcServer
from services.coordinator._runloop import JobFailedError, JobSizing, RunLoop
from services.coordinator._storefaults import Backoff, StoreAbandonedError, StoreRetry
from services.coordinator._transport import Gate, Transport
from services.coordinator._verify import Verifier, VerifyPolicy, same_result
from services.coordinator._zenoh import ZenohTransport

__all__ = ["COORDINATOR_CALLS", "STATUS_BEFORE", "STORE_WRITES", "Backoff", "Coordinator",
           "CoordinatorApi", "CoordinatorError", "Dispatcher", "Gate", "InProcessLink",
           "InProcessTransport", "Job", "JobFailedError", "JobSizing", "PendingQuery",
           "RemoteCoordinator", "RpcAddress", "RpcClient", "RpcError", "RpcServer", "RunLoop",
           "StoreAbandonedError", "StoreRetry", "Transport", "Verifier", "VerifyPolicy",
           "ZenohTransport", "same_result"]
