"""Alembic migrations of the store's schema (a package so installs ship them)."""
