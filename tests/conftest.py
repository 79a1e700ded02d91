"""Shared fixtures; hypothesis profile (deterministic, no deadline)."""

from __future__ import annotations

import os

import pytest
from hypothesis import Phase, settings

from spr3pin.spr3.params import paper_params

settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True)
# Under mutation testing (scripts/mutation.py; mutmut sets MUTANT_UNDER_TEST) the same examples, without
# shrinking a failure: a mutant is killed by the first failing example, its minimal form is not needed.
settings.register_profile("mutation", max_examples=60, deadline=None, derandomize=True,
                          phases=(Phase.explicit, Phase.reuse, Phase.generate))
settings.load_profile("mutation" if os.environ.get("MUTANT_UNDER_TEST") else "ci")


@pytest.fixture(scope="session")
def params():
    return paper_params()


