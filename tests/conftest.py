"""Shared test settings: a seeded generator and a bounded hypothesis profile."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

# deterministic (derandomize) and leaving no example database in the working tree
settings.register_profile("dipc", max_examples=200, deadline=None, derandomize=True,
                          database=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dipc-long", max_examples=5000, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("DIPC_HYPOTHESIS_PROFILE", "dipc"))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240611)
