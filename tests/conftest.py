"""Shared fixtures: real SUMO (libsumo) on the bundled arterial5 scenario, short windows."""

from __future__ import annotations

import dataclasses
import gc
import subprocess
import sys
from pathlib import Path

import pytest

from tsc_env.scenarios import get_scenario
from tsc_env.simulation import sumo_binary, sumo_home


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


@pytest.fixture(scope="session")
def user_model(tmp_path_factory) -> Path:
    """A 2x2 signalized grid with 10 minutes of seeded random trips, and its .sumocfg."""
    d = tmp_path_factory.mktemp("user_model")
    subprocess.run([sumo_binary("netgenerate"), "--grid", "--grid.number", "2",
                    "--grid.length", "200", "--grid.attach-length", "150",
                    "--default-junction-type", "traffic_light", "--tls.default-type", "static",
                    "-o", str(d / "grid.net.xml")], check=True, capture_output=True)
    subprocess.run([sys.executable, str(Path(sumo_home()) / "tools" / "randomTrips.py"),
                    "-n", str(d / "grid.net.xml"), "-o", str(d / "grid.rou.xml"), "-b", "0",
                    "-e", "600", "-p", "2.5", "--seed", "1", "--fringe-factor", "10",
                    "--validate"], check=True, capture_output=True, cwd=d)
    (d / "grid.sumocfg").write_text(
        "<configuration><input><net-file value=\"grid.net.xml\"/>"
        "<route-files value=\"grid.rou.xml\"/></input>"
        "<time><begin value=\"0\"/><end value=\"600\"/></time></configuration>")
    return d / "grid.sumocfg"
