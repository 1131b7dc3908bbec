"""Fixtures: `path` runs a test once per evaluation path (see helpers.PATHS)."""

from __future__ import annotations

import pytest

from helpers import PATHS


@pytest.fixture(params=PATHS)
def path(request) -> str:
    return request.param
