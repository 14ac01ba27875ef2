"""Shared fixtures: real SUMO (libsumo) on the bundled arterial5 scenario, short windows."""

from __future__ import annotations

import dataclasses
import gc

import pytest

from tsc_env.scenarios import get_scenario


@pytest.fixture(scope="session")
def arterial5():
    return get_scenario("arterial5")


@pytest.fixture(scope="session")
def short_arterial5(arterial5):
    """arterial5 with a 4-cycle window (600 s) and a 60-s warm-up: fast but real."""
    return dataclasses.replace(arterial5, end_s=arterial5.begin_s + 600, warmup_s=60)


@pytest.fixture(autouse=True)
def _release_simulations():
    """Every test leaves no live libsumo run behind (one per process)."""
    yield
    gc.collect()
