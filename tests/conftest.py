"""Shared fixtures; hypothesis profile (deterministic, no deadline)."""

from __future__ import annotations

import pytest
from hypothesis import settings

from spr3pin.spr3.params import paper_params

settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True)
settings.load_profile("ci")


@pytest.fixture(scope="session")
def params():
    return paper_params()


