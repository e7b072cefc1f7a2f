"""The API's settings (pydantic-settings, env vars ``PLUMEFORGE_*``), built by the caller."""

from __future__ import annotations

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

__all__ = ["Settings"]


class Settings(BaseSettings):
    """Where the API listens, who may change things and how big a request may be.

    Built in ``main()`` (``plumeforge up``) or by a test and passed to
    :func:`services.api.create_app`, never read at import time.
    """

    model_config = SettingsConfigDict(env_prefix="PLUMEFORGE_", extra="ignore")

    host: str = Field("127.0.0.1", description="bind address (loopback unless told)")
    port: int = Field(8000, ge=0, le=65535)
    api_token: str | None = Field(None, description="Bearer token required by POST/PUT/"
                                  "PATCH/DELETE when set")
    cors_origins: list[str] = Field(default_factory=list,
                                    description="origins allowed by CORS (none by default)")
    validation_threads: int = Field(2, ge=1, le=64, description="concurrent validations")
    max_body_bytes: int = Field(1 << 20, ge=1, description="largest request body (bytes); "
                                "larger ones get 413 before they are read")
    # 10^8: ~670× the largest bundled experiment (500 × 100 × 3 = 1.5·10^5), ~18 h of this
    # 2-core machine's ~1,500 evaluations/s, about half an hour on 64 such cores
    max_run_evaluations: int = Field(10**8, ge=1, description="largest population × "
                                     "generations × evaluations a run may ask for")
    max_campaign_runs: int = Field(10_000, ge=1, description="most runs (cells × trials) a "
                                   "campaign may ask for")
    campaign_concurrency: int = Field(4, ge=1, le=1024, description="runs of one campaign "
                                      "evolving at once")
