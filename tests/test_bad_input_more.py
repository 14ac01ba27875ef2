"""Residual bad input of the env's constructor: a cycle that is not a whole number of seconds and
an unknown backend are refused at construction, naming the parameter, the value and what is
valid, before anything is read or made (no scenario lookup, no work folder, no SUMO)."""

from __future__ import annotations

import tempfile
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import tsc_env  # noqa: F401  (registers the tsc/* ids)
from tsc_env import CycleSignalEnv
from tsc_env.simulation import SimulationConfig

NO_SUCH = "no-such-scenario"  # looking it up would fail: the argument check comes first


@pytest.fixture
def work_folders(tmp_path, monkeypatch):
    """The env's work folders made during the test: ``tempfile`` is pointed at this test's own
    folder, so folders that other tests (other xdist workers) make in the shared temporary
    folder at the same time do not count."""
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))

    def made() -> set[Path]:
        return set(Path(tempfile.gettempdir()).glob("tsc-env-*"))

    return made


@pytest.mark.parametrize("value", [121.5, 150.25, float("nan"), float("inf"), 0, -150, True,
                                   "150", np.float64(99.9), [150]])
def test_cycle_s_must_be_a_whole_number_of_seconds(value, work_folders):
    with pytest.raises(ValueError) as err:
        CycleSignalEnv(NO_SUCH, cycle_s=value)
    msg = str(err.value)
    assert f"cycle_s={value!r}" in msg and "whole number of seconds" in msg
    assert work_folders() == set()


def test_cycle_s_121_5_names_the_value_and_what_is_valid(short_arterial5):
    with pytest.raises(ValueError, match=r"cycle_s=121\.5; expected a whole number of seconds"):
        CycleSignalEnv(short_arterial5, cycle_s=121.5)


def test_a_whole_cycle_given_as_float_is_that_cycle(short_arterial5):
    env = CycleSignalEnv(short_arterial5, cycle_s=130.0)
    assert env.cycle_s == 130 and isinstance(env.cycle_s, int)
    env.close()


@pytest.mark.parametrize("value", ["vissim", "LIBSUMO", "", None, 1])
def test_unknown_backend_is_refused_at_construction(value, work_folders):
    with pytest.raises(ValueError) as err:
        CycleSignalEnv(NO_SUCH, backend=value)
    msg = str(err.value)
    assert f"backend={value!r}" in msg
    assert all(f"'{b}'" in msg for b in ("auto", "libsumo", "traci")), msg
    assert work_folders() == set()


def test_the_work_folder_check_sees_the_env_s_folder(short_arterial5, work_folders):
    """The check above can fail: a valid env makes its folder where the fixture looks, and
    ``close`` removes it."""
    env = CycleSignalEnv(short_arterial5)
    assert len(work_folders()) == 1
    env.close()
    assert work_folders() == set()


def test_unknown_backend_through_make_and_gymnasium():
    import pettingzoo

    with pytest.raises(ValueError, match=r"backend='vissim'; valid: 'auto'"):
        pettingzoo.make("parallel", "tsc/Arterial5-v0", backend="vissim")
    with pytest.raises(ValueError, match=r"backend='vissim'; valid: 'auto'"):
        gymnasium.make("tsc/SynthGrid1x1-v0", backend="vissim")


def test_unknown_backend_is_refused_by_the_simulation_config_too():
    with pytest.raises(ValueError, match=r"backend='vissim'; valid: 'auto'"):
        SimulationConfig(net_file="x.net.xml", route_files=(), begin_s=0, end_s=10,
                         backend="vissim")


@pytest.mark.parametrize("value", ["all", "Numeric", None])
def test_unknown_infos_mode_is_refused_at_construction(value):
    with pytest.raises(ValueError) as err:
        CycleSignalEnv(NO_SUCH, infos=value)
    msg = str(err.value)
    assert f"infos={value!r}" in msg
    assert all(f"'{m}'" in msg for m in ("auto", "numeric", "full")), msg
