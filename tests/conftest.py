"""Suite-wide fixtures."""

from __future__ import annotations

import pytest

from haptic_drake import catalog


@pytest.fixture(autouse=True)
def _no_user_catalogue(monkeypatch):
    """Every test sees the built-in objects only, whatever the shell that runs the suite
    has set (``HAPTIC_DRAKE_CATALOG``, ``HAPTIC_DRAKE_CACHE``), and leaves no user
    catalogue behind for the next test (``use_catalog`` sets the variable itself)."""
    monkeypatch.delenv(catalog.CATALOG_ENV, raising=False)
    monkeypatch.delenv("HAPTIC_DRAKE_CACHE", raising=False)
    catalog.forget_catalogs()
    yield
    catalog.use_catalog(None)
    catalog.forget_catalogs()
