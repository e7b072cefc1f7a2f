"""The API's settings (pydantic-settings, env vars ``PLUMEFORGE_*``), built by the caller."""

from __future__ import annotations

import ipaddress
import json
import os
from pathlib import Path
from typing import Annotated, Any

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

from common.config import ConfigSource

__all__ = ["Settings"]

LOOPBACK_NAMES = ("localhost", "127.0.0.1", "::1")
ANY_ADDRESS = ("0.0.0.0", "::", "")


class Settings(BaseSettings):
    """Where the API listens, for which host names, who may change things, which configs a
    request may name and how big a request may be.

    Built in ``main()`` (``plumeforge up``) or by a test and passed to
    :func:`services.api.create_app`, never read at import time.
    """

    model_config = SettingsConfigDict(env_prefix="PLUMEFORGE_", extra="ignore")

    host: str = Field("127.0.0.1", description="bind address (loopback unless told)")
    port: int = Field(8000, ge=0, le=65535)
    allowed_hosts: Annotated[list[str], NoDecode] = Field(
        default_factory=list, description="host names a request's Host header may give "
        "(comma-separated in the env var; '*' any, '*.example.org' its subdomains); empty: "
        "the bound host (with localhost, 127.0.0.1 and ::1 when it is loopback), any when "
        "bound to 0.0.0.0 or ::")
    api_token: str | None = Field(None, description="Bearer token required by POST/PUT/"
                                  "PATCH/DELETE when set")
    cors_origins: list[str] = Field(default_factory=list,
                                    description="origins allowed by CORS (none by default)")
    config_dirs: Annotated[list[Path], NoDecode] = Field(
        default_factory=list, description="directories whose files a submitted experiment "
        "or campaign may name (besides the bundled configs; os.pathsep-separated in the env "
        "var); none by default")
    validation_threads: int = Field(2, ge=1, le=64, description="concurrent validations")
    max_body_bytes: int = Field(1 << 20, ge=1, description="largest request body (bytes); "
                                "larger ones get 413 before they are read")
    # 10^8: ~670× the largest bundled experiment (500 × 100 × 3 = 1.5·10^5), ~18 h of this
    # 2-core machine's ~1,500 evaluations/s, about half an hour on 64 such cores
    max_run_evaluations: int = Field(10**8, ge=1, description="largest population × "
                                     "generations × evaluations a run may ask for")
    max_campaign_runs: int = Field(10_000, ge=1, description="most trials (cells × trials, "
                                   "transfer cells included) a campaign may ask for")
    campaign_concurrency: int = Field(4, ge=1, le=1024, description="runs of one campaign "
                                      "evolving at once")

    @field_validator("allowed_hosts", mode="before")
    @classmethod
    def _host_list(cls, value: Any) -> Any:
        """A comma-separated string (the env var), or a JSON list."""
        if isinstance(value, str):
            if value.lstrip().startswith("["):
                return json.loads(value)
            return [h.strip() for h in value.split(",") if h.strip()]
        return value

    @field_validator("config_dirs", mode="before")
    @classmethod
    def _dir_list(cls, value: Any) -> Any:
        """An os.pathsep-separated string (the env var), or a list."""
        if isinstance(value, str):
            return [d for d in value.split(os.pathsep) if d.strip()]
        return value

    @field_validator("config_dirs")
    @classmethod
    def _existing_dirs(cls, dirs: list[Path]) -> list[Path]:
        out = []
        for d in dirs:
            resolved = d.expanduser().resolve()
            if not resolved.is_dir():
                raise ValueError(f"config dir {str(d)!r} is not a directory")
            out.append(resolved)
        return out

    @property
    def configs(self) -> ConfigSource:
        """What a submitted document may name: bundled configs and files of config_dirs, by
        name only."""
        return ConfigSource.names_only(self.config_dirs)

    @property
    def hosts(self) -> list[str]:
        """The Host header values served: allowed_hosts, else derived from the bind address."""
        if self.allowed_hosts:
            return [h.lower() for h in self.allowed_hosts]
        host = self.host.strip("[]").lower()
        if host in ANY_ADDRESS:
            return ["*"]
        if host in LOOPBACK_NAMES or _is_loopback(host):
            return list(dict.fromkeys([host, *LOOPBACK_NAMES]))
        return [host]


def _is_loopback(host: str) -> bool:
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
