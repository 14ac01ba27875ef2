"""Emissions and fuel: SUMO's emissions device in the episode metrics (from tripinfo's
``<emissions>``), the device changing no traffic, the bench's columns, the CO2 rewards."""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from tsc_env import CycleSignalEnv
from tsc_env.bench.report import TABLE_METRICS, write_tables
from tsc_env.controllers import run_actuated
from tsc_env.metrics import EMISSION_METRICS, METRIC_NAMES, EpisodeMetrics, episode_metrics
from tsc_env.network import network_edges
from tsc_env.rewards import co2_cycle_reward, needs_co2, resolve_reward
from tsc_env.sim_process import start_simulation
from tsc_env.simulation import EDGE_CO2, LANE_QUEUE, sumo_binary

ENV_MODULE = importlib.import_module("tsc_env.env")  # (``tsc_env.env`` is also a function)

OLD_METRICS = ("waiting_time_s", "delay_s", "travel_time_s", "inserted", "arrived", "undeparted",
               "teleports", "objective")


@pytest.fixture(scope="module")
def tiny_arterial5():
    """arterial5, two 150-s cycles after a 60-s warm-up."""
    from tsc_env.scenarios import get_scenario

    sc = get_scenario("arterial5")
    return dataclasses.replace(sc, end_s=sc.begin_s + 300, warmup_s=60)


def tripinfo_emissions(path, begin_s: float) -> tuple[int, dict[str, float]]:
    """By hand from SUMO's XML: the window's inserted vehicles and their summed CO2_abs, fuel_abs,
    NOx_abs (mg); every one of them must carry an ``<emissions>`` record."""
    n, total = 0, {"CO2_abs": 0.0, "fuel_abs": 0.0, "NOx_abs": 0.0}
    for trip in ET.parse(path).getroot().iter("tripinfo"):
        if float(trip.get("depart")) < begin_s:  # warm-up departures, and undeparted (-1)
            continue
        em = trip.find("emissions")
        assert em is not None, trip.get("id")
        n += 1
        for k in total:
            total[k] += float(em.get(k))
    return n, total


def test_metric_names_are_appended():
    assert METRIC_NAMES[:8] == OLD_METRICS  # existing names and order unchanged
    assert METRIC_NAMES[8:] == EMISSION_METRICS


def test_env_emission_metrics_equal_sumo_tripinfo(tiny_arterial5):
    sc = tiny_arterial5
    env = CycleSignalEnv(sc, infos="full")
    try:
        cfg = env.sumo_config(3)
        assert "--device.emissions.probability" in cfg.command()
        env.reset(seed=3)
        while env.agents:
            _, _, _, _, infos = env.step({a: env.base_plan[a].greens_s for a in env.agents})
        m = env.episode_metrics
        n, mg = tripinfo_emissions(cfg.tripinfo_file, sc.begin_s)
    finally:
        env.close()
    assert n == m.inserted > 100
    want = {"co2_g": mg["CO2_abs"] / 1e3 / n, "fuel_g": mg["fuel_abs"] / 1e3 / n,
            "nox_g": mg["NOx_abs"] / 1e3 / n, "co2_total_kg": mg["CO2_abs"] / 1e6,
            "fuel_total_kg": mg["fuel_abs"] / 1e6, "nox_total_kg": mg["NOx_abs"] / 1e6}
    assert {k: getattr(m, k) for k in want} == pytest.approx(want, rel=1e-12)
    assert infos["J1"]["episode"]["co2_g"] == m.co2_g
    # plausible magnitudes for passenger cars (HBEFA default class): ~100-1000 g CO2 per trip
    # of about a kilometre, and fuel (mg, SUMO >= 1.14) about CO2 / 3.1
    assert 100 < m.co2_g < 1000 and m.co2_g / m.fuel_g == pytest.approx(3.1, rel=0.05)


def test_emissions_device_changes_no_traffic(tiny_arterial5, tmp_path):
    """Plain SUMO with and without the device: the same existing metrics; without it the
    emission metrics are NaN (not measured), never 0."""
    sc = tiny_arterial5
    env = CycleSignalEnv(sc)  # open: its base-plan file lives in its work folder
    cfg = env.sumo_config(1)
    out = {}
    try:
        for on in (True, False):
            c = dataclasses.replace(cfg, emissions=on, tripinfo_file=str(tmp_path / f"ti{on}.xml"),
                                    statistics_file=str(tmp_path / f"st{on}.xml"))
            subprocess.run(c.command(sumo_binary()), check=True, capture_output=True)
            out[on] = episode_metrics(c.tripinfo_file, sc.begin_s, sc.end_s, 5,
                                      c.statistics_file)
    finally:
        env.close()
    for k in OLD_METRICS:
        assert getattr(out[True], k) == getattr(out[False], k), k
    assert all(math.isfinite(getattr(out[True], k)) for k in EMISSION_METRICS)
    assert all(math.isnan(getattr(out[False], k)) for k in EMISSION_METRICS)


def test_actuated_baseline_measures_emissions(tiny_arterial5):
    m = run_actuated(tiny_arterial5, seed=0)
    assert m.inserted > 100
    assert all(math.isfinite(getattr(m, k)) and getattr(m, k) > 0 for k in EMISSION_METRICS)


def test_bench_tables_show_co2_and_csv_every_metric(tmp_path):
    ep = {m: float(i + 1) for i, m in enumerate(METRIC_NAMES)}
    old = {m: ep[m] for m in OLD_METRICS}  # a results.json episode from before the emissions
    done = {"s|a|0": {"scenario": "s", "controller": "a", "seed": 0, **ep},
            "s|a|1": {"scenario": "s", "controller": "a", "seed": 1, **ep},
            "s|b|0": {"scenario": "s", "controller": "b", "seed": 0, **old}}
    summary = write_tables(done, ["s"], ["a", "b"], [0, 1], tmp_path)
    assert "co2_g" in TABLE_METRICS
    md = (tmp_path / "table.md").read_text().splitlines()
    assert md[2].split(" | ")[-1] == "co2_g |"
    assert md[4].endswith(f"| {ep['co2_g']:.2f} ± 0.00 |")
    assert md[5].endswith("| nan ± nan |")  # the old episode: not measured
    header, row_a, _ = (tmp_path / "table.csv").read_text().splitlines()
    assert header.split(",")[3:] == [f"{m}_{s}" for m in METRIC_NAMES for s in ("mean", "std")]
    assert float(row_a.split(",")[3 + 2 * METRIC_NAMES.index("nox_total_kg")]) == ep[
        "nox_total_kg"]
    rows = {r["controller"]: r for r in summary["rows"]}
    assert rows["a"]["fuel_g"] == {"mean": ep["fuel_g"], "std": 0.0}
    assert json.loads((tmp_path / "summary.json").read_text())["rows"][0]["co2_total_kg"]


# -- CO2 rewards ---------------------------------------------------------------------------------

def test_co2_reward_modes_and_formula():
    info = {"reward_co2_local": -2.0, "reward_co2_global": -7.0}
    assert resolve_reward("co2")("J1", -1.0, -3.0, info) == -7.0
    assert resolve_reward("co2-global")("J1", -1.0, -3.0, info) == -7.0
    assert resolve_reward("co2-local")("J1", -1.0, -3.0, info) == -2.0
    assert resolve_reward("global")("J1", -1.0, -3.0, info) == -3.0
    assert needs_co2("co2") and needs_co2("co2-local") and not needs_co2("global")
    assert not needs_co2(lambda *a: 0.0)

    def custom(agent, local, glob, info):
        return info["reward_co2_local"] + glob

    custom.needs_co2 = True
    assert needs_co2(custom)
    # 150 g in a 150-s cycle with 5-s sampling steps: ell = 30, r = -5 g per sampling step
    assert co2_cycle_reward(150_000.0, 150, 5) == pytest.approx(-5.0)
    with pytest.raises(ValueError, match="co2-local"):
        resolve_reward("nox")


def test_accumulate_edges_reads_co2_and_halting_per_second(tiny_arterial5):
    """Every edge (internal ones too) carries every vehicle: per second the edges' CO2 adds up
    to the vehicles' own CO2 (mg/s), and the halting numbers to SUMO's halted vehicles."""
    sc = tiny_arterial5
    env = CycleSignalEnv(sc)
    cfg = dataclasses.replace(env.sumo_config(0), tripinfo_file=None, statistics_file=None)
    edges = network_edges(cfg.net_file, internal=True)
    sim = start_simulation(cfg)  # the env's default backend: libsumo in a child process
    try:
        sim.subscribe_edges(edges, (LANE_QUEUE, EDGE_CO2))
        sim.step(sc.begin_s)
        conn = sim.conn
        for _ in range(30):
            wait, co2 = np.zeros(len(edges)), np.zeros(len(edges))
            sim.accumulate_edges(1, edges, {LANE_QUEUE: wait, EDGE_CO2: co2})
            vehicles = conn.vehicle.getIDList()
            assert co2.sum() == pytest.approx(sum(conn.vehicle.getCO2Emission(v)
                                                  for v in vehicles), rel=1e-9)
            assert wait.sum() == sum(conn.vehicle.getSpeed(v) < 0.1 for v in vehicles)
        assert co2.sum() > 0 and sim.time_s == sc.begin_s + 30
    finally:
        sim.close()
        env.close()


@pytest.mark.skipif(not hasattr(ENV_MODULE, "EDGE_CO2"),
                    reason="the env does not read CO2 yet (the env.py change in the report)")
def test_env_co2_rewards(tiny_arterial5):
    """reward='co2-local' returns infos' reward_co2_local; reading CO2 perturbs nothing (the same
    waiting rewards and metrics as the default reward)."""
    runs = {}
    for reward in ("global", "co2-local", "co2"):
        env = CycleSignalEnv(tiny_arterial5, reward=reward)
        _, infos = env.reset(seed=2)
        if reward != "global":
            assert infos["J1"]["reward_co2_local"] == 0.0
        steps = []
        while env.agents:
            _, r, _, _, infos = env.step({a: env.base_plan[a].greens_s for a in env.agents})
            steps.append((r, infos))
        runs[reward] = steps, env.episode_metrics
        env.close()
    for (r, infos), (_, infos0) in zip(runs["co2-local"][0], runs["global"][0]):
        assert r == {a: i["reward_co2_local"] for a, i in infos.items()}
        assert all(i["reward_local"] == infos0[a]["reward_local"] for a, i in infos.items())
        assert all(i["reward_co2_local"] < 0 for i in infos.values())
        assert all(i["reward_co2_global"] <= min(x["reward_co2_local"] for x in infos.values())
                   for i in infos.values())
        assert "reward_co2_local" not in infos0["J1"]
    for (r, infos), (_, infos1) in zip(runs["co2"][0], runs["co2-local"][0]):
        assert r == {a: i["reward_co2_global"] for a, i in infos.items()}
        assert all(i["reward_co2_global"] == infos1[a]["reward_co2_global"]
                   for a, i in infos.items())
    assert runs["co2"][1] == runs["global"][1] == runs["co2-local"][1]


def _episode(sc, seed, **kwargs):
    env = CycleSignalEnv(sc, **kwargs)
    try:
        env.reset(seed=seed)
        rewards = []
        while env.agents:
            _, r, _, _, _ = env.step({a: env.base_plan[a].greens_s for a in env.agents})
            rewards.append(r)
        return env.episode_metrics, rewards, env.sumo_config(seed).command()
    finally:
        env.close()


def test_env_without_the_emissions_device_runs_the_same_traffic(tiny_arterial5):
    """``emissions=False`` (what NES queries, data collection and checkpoint evaluation use):
    the same rewards and traffic metrics, NaN emission metrics, no device on SUMO's command."""
    on, r_on, cmd_on = _episode(tiny_arterial5, 2)
    off, r_off, cmd_off = _episode(tiny_arterial5, 2, emissions=False)
    assert "--device.emissions.probability" in cmd_on
    assert "--device.emissions.probability" not in cmd_off
    assert r_on == r_off
    for k in OLD_METRICS:
        assert getattr(on, k) == getattr(off, k), k
    assert all(math.isnan(getattr(off, k)) for k in EMISSION_METRICS)


@pytest.mark.parametrize("bad", [0, "no", None])
def test_env_refuses_a_non_bool_emissions(tiny_arterial5, bad):
    with pytest.raises(ValueError, match=r"emissions=.*expected True"):
        CycleSignalEnv(tiny_arterial5, emissions=bad)


def test_metrics_without_emissions_compare_equal():
    """The same run twice: equal metrics and one hash, NaN (not measured) equal to NaN; a
    different value is not equal."""
    a = EpisodeMetrics(50.0, 60.0, 100.0, 10, 9, 0, 0, 250.0)
    b = EpisodeMetrics(50.0, 60.0, 100.0, 10, 9, 0, 0, 250.0)
    assert math.isnan(a.co2_g) and a == b and len({a, b}) == 1
    assert a != dataclasses.replace(b, co2_g=1.0) and a != dataclasses.replace(b, arrived=8)
    assert a != a.to_dict()
