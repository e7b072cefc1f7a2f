"""The wire protocol between coordinator and workers: messages, keys, session configs."""

from common.wire._keys import (
    DEFAULT_ENDPOINT,
    Keys,
    client_config,
    open_session,
    router_config,
    session_config,
)
from common.wire._link import Link, Reply
from common.wire._messages import (
    MAX_MESSAGE_BYTES,
    MAX_METRIC_KEYS,
    MAX_METRIC_ROWS,
    PROTOCOL,
    Hello,
    ItemResult,
    JobItem,
    JobMessage,
    ResultMessage,
    WireError,
    decode,
    encode,
)

__all__ = [
    "DEFAULT_ENDPOINT",
    "MAX_MESSAGE_BYTES",
    "MAX_METRIC_KEYS",
    "MAX_METRIC_ROWS",
    "PROTOCOL",
    "Hello",
    "ItemResult",
    "JobItem",
    "JobMessage",
    "Keys",
    "Link",
    "Reply",
    "ResultMessage",
    "WireError",
    "client_config",
    "decode",
    "encode",
    "open_session",
    "router_config",
    "session_config",
]
