"""Hostile input: plan JSON, scenario files and datasets that are malformed, truncated, of the
wrong scenario or hold out-of-range values are refused with messages naming the field.

(The basic malformed-plan and damaged-dataset cases are in test_plan.py and test_data.py; these
are the ones that used to be accepted silently or to escape as another exception.) Each table of
cases runs in one test that reports every case that fails: per-test overhead (the suite's
autouse ``gc.collect()``) would otherwise cost more than the cases themselves.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest

from tsc_algos.data import DatasetError, OfflineDataset, PlanSource, collect
from tsc_algos.data.collect import dataset_spec_for
from tsc_env.env import CycleSignalEnv
from tsc_env.plan import MAX_DURATION_S, PlanError, SignalPlan
from tsc_env.scenarios import FileScenario, get_scenario


def assert_all_refused(cases: dict, attempt, exc: type[Exception]) -> None:
    """``attempt(name, case)`` must raise ``exc`` whose message holds every needle."""
    problems = []
    for name, (case, needles) in cases.items():
        try:
            attempt(name, case)
        except exc as err:
            msg = str(err)
            missing = [n for n in needles if n not in msg]
            if missing or len(msg) > 400:  # a huge value is cut short, not echoed whole
                problems.append(f"{name}: message lacks {missing} or is too long: {msg[:500]}")
        except Exception as err:
            problems.append(f"{name}: {type(err).__name__} instead of {exc.__name__}: {err}")
        else:
            problems.append(f"{name}: accepted")
    assert not problems, "\n".join(problems)


# -- plans ----------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def plan():
    return get_scenario("arterial5").current_plan()


def mutated(plan: SignalPlan, mutate) -> str:
    d = json.loads(plan.to_json())
    mutate(d)
    return json.dumps(d)


def J1(d):  # the first intersection's JSON object
    return d["intersections"][0]


def _swap_states(d):
    for ph in J1(d)["phases"]:
        ph["state"] = ph["state"].translate(str.maketrans("Gr", "rG"))


HOSTILE_PLANS = {
    "tls_id a number": (lambda d: J1(d).update(tls_id=5), ["'tls_id'", "5"]),
    "tls_id null": (lambda d: J1(d).update(tls_id=None), ["'tls_id'", "None"]),
    "tls_id empty": (lambda d: J1(d).update(tls_id=""), ["'tls_id'", "''"]),
    "state a number": (lambda d: J1(d)["phases"][0].update(state=7), ["phase 0", "'state'"]),
    "state illegal characters": (lambda d: J1(d)["phases"][2].update(state="GGxx!"),
                                 ["'J1'", "phase 2", "'GGxx!'", "SUMO signal characters"]),
    "state empty": (lambda d: J1(d)["phases"][0].update(state=""), ["'J1'", "phase 0", "''"]),
    "state of another length": (lambda d: J1(d)["phases"][1].update(state="GGr"),
                                ["'J1'", "different lengths"]),
    "duration negative": (lambda d: J1(d)["phases"][0].update(duration_s=-12),
                          ["'J1'", "phase 0", "-12"]),
    "duration zero green": (lambda d: J1(d)["phases"][0].update(duration_s=0),
                            ["'J1'", "phase 0", "greens at least 1 s"]),
    "duration huge int": (lambda d: J1(d)["phases"][0].update(duration_s=10**400),
                          ["'J1'", "phase 0", f"at most {MAX_DURATION_S}"]),
    "duration huge float with bound": (
        lambda d: (J1(d)["phases"][0].update(duration_s=1e300), J1(d)["max_green_s"].__setitem__(
            0, 1e300)), ["'J1'", "phase 0", f"at most {MAX_DURATION_S}"]),
    "duration -inf": (lambda d: J1(d)["phases"][0].update(duration_s=-math.inf),
                      ["'J1'", "phase 0 duration_s", "-inf"]),
    "bound above a day": (lambda d: J1(d)["max_green_s"].__setitem__(0, MAX_DURATION_S + 1),
                          ["'J1'", "green 0 bounds", str(MAX_DURATION_S + 1)]),
    "bound negative": (lambda d: J1(d)["min_green_s"].__setitem__(1, -10),
                       ["'J1'", "green 1 bounds", "-10"]),
    "bound bool": (lambda d: J1(d)["min_green_s"].__setitem__(1, True),
                   ["'J1'", "min_green_s", "True"]),
    "bounds a string": (lambda d: J1(d).update(min_green_s="10"), ["'J1'", "'min_green_s'",
                                                                  "list"]),
    "green index points at a yellow": (lambda d: J1(d)["green_indices"].__setitem__(1, 1),
                                       ["'J1'", "green 1 lasts 3 s", "[10, 120]"]),
    "green above its bound": (lambda d: J1(d)["phases"][0].update(duration_s=121),
                              ["'J1'", "121", "[10, 120]"]),
    "unknown program field": (lambda d: J1(d).update(offset=7), ["'J1'", "'offset'"]),
    "unknown phase field": (lambda d: J1(d)["phases"][0].update(minDur=5),
                            ["'J1'", "phases[0]", "'minDur'"]),
    "unknown plan field": (lambda d: d.update(cycle_s=90), ["plan", "'cycle_s'"]),
    "phase a list": (lambda d: J1(d)["phases"].__setitem__(0, [12, "GGrr"]),
                     ["'J1'", "phases[0]", "object"]),
    "phases an object": (lambda d: J1(d).update(phases={"0": {"state": "G", "duration_s": 5}}),
                         ["'J1'", "'phases'", "list"]),
    "second intersection repeats the first": (
        lambda d: d["intersections"].__setitem__(1, dict(J1(d))), ["duplicate", "'J1'"]),
}


def test_hostile_plan_json_is_refused_naming_the_field(plan):
    assert_all_refused(HOSTILE_PLANS, lambda _, mutate: SignalPlan.from_json(mutated(plan, mutate)),
                       PlanError)


@pytest.mark.parametrize("text", [
    '{"format": "tsc-plan/1", "intersections": [{"tls_id": "J1", "phases": [{"state": "G", '
    '"duration_s": NaN}], "green_indices": [0], "min_green_s": [5], "max_green_s": [9]}]}',
    "[" * 100_000 + "]" * 100_000,
    '{"format": "tsc-plan/1", "intersections": [{"tls_id": "J1", "phases": [{"state": "G", '
    '"duration_s": 1' + "0" * 5000 + "}]}]}",
])
def test_pathological_json_is_a_plan_error(text):
    with pytest.raises(PlanError):
        SignalPlan.from_json(text)


def test_truncated_plan_file_names_the_file(plan, tmp_path):
    text = plan.to_json()
    for cut in (1, len(text) // 3, len(text) - 2):
        path = tmp_path / f"cut{cut}.json"
        path.write_text(text[:cut])
        with pytest.raises(PlanError, match=re.escape(str(path)) + ": plan JSON is malformed"):
            SignalPlan.load(path)
    binary = tmp_path / "plan.bin"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(PlanError, match=r"plan\.bin: not a plan JSON file"):
        SignalPlan.load(binary)


def test_plan_of_another_network_is_refused(plan, user_model):
    grid = FileScenario.from_sumocfg(user_model).current_plan()
    with pytest.raises(PlanError, match=r"intersections \['A0'.*missing \['J1'"):
        grid.check_compatible(plan)
    swapped = SignalPlan.from_json(mutated(plan, _swap_states))
    with pytest.raises(PlanError, match="'J1': phase 0 state 'GGGGGGrGGGGGGr' differs"):
        swapped.check_compatible(plan)
    longer = SignalPlan.from_json(mutated(
        plan, lambda d: J1(d)["phases"][1].update(duration_s=5)))
    with pytest.raises(PlanError, match=r"'J1': transition phase 1 lasts 5 s; the network's lasts "
                                        r"3 s"):
        longer.check_compatible(plan)
    regreened = SignalPlan.from_json(mutated(
        plan, lambda d: (J1(d)["green_indices"].pop(), J1(d)["min_green_s"].pop(),
                         J1(d)["max_green_s"].pop())))
    with pytest.raises(PlanError, match="'J1': green phases"):
        regreened.check_compatible(plan)
    # other greens and other bounds are a plan of the same network
    plan.with_vector(plan.to_vector() + np.array([-2, 2] + [0] * 12)).check_compatible(plan)
    SignalPlan.from_json(mutated(plan, lambda d: J1(d)["max_green_s"].__setitem__(0, 90))
                         ).check_compatible(plan)


def test_env_refuses_a_plan_for_other_intersections(short_arterial5, user_model):
    grid = FileScenario.from_sumocfg(user_model).current_plan()
    with pytest.raises(PlanError, match="do not match scenario 'arterial5'"):
        CycleSignalEnv(short_arterial5, plan=grid)


def test_env_refuses_a_plan_with_other_signal_programs(short_arterial5, plan):
    swapped = SignalPlan.from_json(mutated(plan, _swap_states))
    with pytest.raises(PlanError, match="'J1'"):
        CycleSignalEnv(short_arterial5, plan=swapped)


def test_nes_and_collection_refuse_a_foreign_base_plan_before_any_query(short_arterial5, plan,
                                                                        tmp_path):
    from tsc_algos.nes import NESConfig
    from tsc_algos.nes.run import run_nes

    swapped = SignalPlan.from_json(mutated(plan, _swap_states))
    with pytest.raises(PlanError, match="base plan, intersection 'J1'"):
        run_nes(short_arterial5, tmp_path / "nes", NESConfig(budget=4, pairs=2),
                base_plan=swapped, evaluator="sequential")
    assert not (tmp_path / "nes" / "dataset").exists()
    with pytest.raises(PlanError, match="source 1 plan, intersection 'J1'"):
        collect(str(tmp_path / "ds"), short_arterial5,
                [PlanSource(plan.to_json()), PlanSource(swapped.to_json())], seeds=[0])
    assert not (tmp_path / "ds").exists()


# -- scenario files -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory):
    """A copy of arterial5's net and routes, for .sumocfg files to point at."""
    a5 = get_scenario("arterial5").files()
    d = tmp_path_factory.mktemp("model")
    shutil.copy(a5.net_file, d / "a.net.xml")
    shutil.copy(a5.route_files[0], d / "a.rou.xml")
    net = (d / "a.net.xml").read_text()
    (d / "trunc.net.xml").write_text(net[: len(net) // 2])
    (d / "garbage.net.xml").write_text("hello, not xml")
    (d / "notls.net.xml").write_text(re.sub(r"<tlLogic.*?</tlLogic>", "", net, flags=re.S))
    return d


def sumocfg(net="a.net.xml", routes="a.rou.xml", begin="0", end="600") -> str:
    return (f'<configuration><input><net-file value="{net}"/><route-files value="{routes}"/>'
            f'</input><time><begin value="{begin}"/><end value="{end}"/></time></configuration>')


HOSTILE_CFGS = {
    "begin not a number": (sumocfg(begin="soon"), ["<begin>", "'soon'"]),
    "end NaN": (sumocfg(end="nan"), ["<end>", "'nan'"]),
    "end infinite": (sumocfg(end="inf"), ["<end>", "'inf'"]),
    "begin negative": (sumocfg(begin="-100"), ["<begin>", "'-100'"]),
    "end fractional": (sumocfg(end="600.5"), ["<end>", "'600.5'", "whole"]),
    "end before begin": (sumocfg(begin="600", end="60"), ["end_s=60", "begin_s=600"]),
    "truncated": (sumocfg()[:70], ["not a readable SUMO configuration"]),
    "empty": ("", ["not a readable SUMO configuration"]),
    "not a configuration": ("<routes/>", ["not a SUMO configuration", "<routes>"]),
    "two nets": (sumocfg(net="a.net.xml,a.net.xml"), ["<net-file>", "2 files"]),
    "net is a route file": (sumocfg(net="a.rou.xml"), ["a.rou.xml", "not a SUMO net",
                                                      "<routes>"]),
    "net is not XML": (sumocfg(net="garbage.net.xml"), ["garbage.net.xml", "not readable XML"]),
}


def test_hostile_sumocfg_is_refused_naming_the_field(model_dir):
    def attempt(name, text):
        path = model_dir / f"{name.replace(' ', '_')}.sumocfg"
        path.write_text(text)
        FileScenario.from_sumocfg(path)

    assert_all_refused(HOSTILE_CFGS, attempt, ValueError)


HOSTILE_WINDOW_KEYS = {
    "unknown key": ("stop=600", ["'stop=600'", "known key", "begin", "end", "warmup"]),
    "no value": ("end", ["'end'", "key=value"]),
    "key twice": ("end=300,end=400", ["'end'", "twice"]),
    "not a number": ("end=soon", ["end='soon'", "not a number"]),
    "fractional": ("end=300.5", ["end=300.5", "whole"]),
    "negative": ("warmup=-60", ["warmup=-60", "[0, inf)"]),
    "infinite": ("end=inf", ["end=inf", "whole"]),
    "end before the warm-up ends": ("end=100,warmup=200", ["end_s=100", "begin_s=200"]),
}


def test_hostile_window_keys_are_refused_naming_the_key(model_dir):
    path = model_dir / "window.sumocfg"
    path.write_text(sumocfg())
    assert_all_refused(HOSTILE_WINDOW_KEYS, lambda _, keys: get_scenario(f"{path}:{keys}"),
                       ValueError)


def test_window_keys_set_the_window(model_dir):
    path = model_dir / "window.sumocfg"
    path.write_text(sumocfg(begin="0", end="600"))
    sc = get_scenario(f"{path}:begin=60:end=900,warmup=120")  # both separators
    assert (sc.start_s, sc.begin_s, sc.end_s, sc.warmup_s) == (60, 180, 900, 120)
    assert get_scenario(str(path)).end_s == 600  # without keys: the file's window


@pytest.mark.parametrize("net, exc, needles", [
    ("missing.net.xml", FileNotFoundError, ["missing.net.xml"]),
    (".", FileNotFoundError, ["not a file"]),
])
def test_sumocfg_pointing_at_no_file_is_refused(model_dir, net, exc, needles):
    path = model_dir / "nofile.sumocfg"
    path.write_text(sumocfg(net=net))
    with pytest.raises(exc) as err:
        FileScenario.from_sumocfg(path)
    for needle in needles:
        assert needle in str(err.value)


@pytest.mark.parametrize("net, needles", [
    ("trunc.net.xml", ["trunc.net.xml", "not a readable SUMO net"]),
    ("notls.net.xml", ["notls.net.xml", "no signalized intersection"]),
])
def test_unusable_net_is_refused_before_an_env_exists(model_dir, net, needles):
    path = model_dir / "broken_net.sumocfg"
    path.write_text(sumocfg(net=net))
    sc = FileScenario.from_sumocfg(path)
    with pytest.raises(ValueError) as err:
        CycleSignalEnv(sc)
    for needle in needles:
        assert needle in str(err.value)


def test_sumocfg_with_whole_float_times_is_accepted(model_dir):
    path = model_dir / "floats.sumocfg"
    path.write_text(sumocfg(begin="0.0", end="600.00"))
    sc = FileScenario.from_sumocfg(path)
    assert (sc.begin_s, sc.end_s) == (0, 600)


# -- datasets -------------------------------------------------------------------------------------

CHUNK = "s000-seed0"


@pytest.fixture(scope="module")
def recorded(tmp_path_factory, arterial5):
    """One episode of two 150-s cycles (T=2 transitions, 5 agents, P=5 greens, D=46)."""
    sc = dataclasses.replace(arterial5, end_s=arterial5.begin_s + 300, warmup_s=30)
    root = tmp_path_factory.mktemp("dataset")
    collect(str(root), sc, [PlanSource(sc.current_plan().to_json())], seeds=[0], workers=1)
    return root


@pytest.fixture
def damaged(recorded, tmp_path):
    root = tmp_path / "copy"
    shutil.copytree(recorded, root)
    return root


def _edit_metadata(root: Path, **changes) -> None:
    meta = json.loads((root / "metadata.json").read_text())
    meta.update(changes)
    (root / "metadata.json").write_text(json.dumps(meta))


HOSTILE_METADATA = {
    "agents a string": ({"agents": "J1J2J3J4J5"}, ["'agents'", "list"]),
    "agents numbers": ({"agents": [1, 2, 3, 4, 5]}, ["'agents'", "strings"]),
    "agents repeated": ({"agents": ["J1", "J1", "J3", "J4", "J5"]}, ["'agents'", "repeats"]),
    "n_greens fractional": ({"n_greens": [5.5, 3, 2, 2, 2]}, ["'n_greens'", "5.5"]),
    "n_greens strings": ({"n_greens": ["5", "3", "2", "2", "2"]}, ["'n_greens'", "'5'"]),
    "n_greens negative": ({"n_greens": [-5, 3, 2, 2, 2]}, ["'n_greens'", "-5"]),
    "n_greens bool": ({"n_greens": [True, 3, 2, 2, 2]}, ["'n_greens'", "True"]),
    "n_greens absurd": ({"n_greens": [10**12, 3, 2, 2, 2]}, ["'n_greens'"]),
    "obs_dims zero": ({"obs_dims": [0, 34, 30, 30, 30]}, ["'obs_dims'", "0"]),
    "delta_s zero": ({"delta_s": 0}, ["'delta_s'", "0"]),
    "delta_s negative": ({"delta_s": -5}, ["'delta_s'", "-5"]),
    "delta_s fractional": ({"delta_s": 2.5}, ["'delta_s'", "2.5"]),
    "scenario a number": ({"scenario": 5}, ["'scenario'", "5"]),
    "scenario empty": ({"scenario": ""}, ["'scenario'", "''"]),
    "scenario null": ({"scenario": None}, ["'scenario'", "None"]),
    "observation a list": ({"observation": ["default"]}, ["'observation'"]),
    "extra not an object": ({"extra": 5}, ["'extra'"]),
}


def test_hostile_metadata_is_refused_naming_the_field(damaged):
    original = (damaged / "metadata.json").read_text()

    def attempt(_, changes):
        (damaged / "metadata.json").write_text(original)
        _edit_metadata(damaged, **changes)
        OfflineDataset.open(damaged)

    assert_all_refused({k: (c, [*n, "metadata.json"]) for k, (c, n) in HOSTILE_METADATA.items()},
                       attempt, DatasetError)


def test_dataset_of_another_scenario_is_refused_when_asked(recorded, arterial5):
    spec = dataset_spec_for(arterial5)
    assert OfflineDataset.open(recorded, scenario="arterial5", spec=spec).spec == spec
    with pytest.raises(DatasetError, match=r"recorded on scenario 'arterial5' \(metadata field "
                                           r"'scenario'\), not on 'cologne8'"):
        OfflineDataset.open(recorded, scenario="cologne8")
    other = dataclasses.replace(spec, delta_s=10, agents=tuple(reversed(spec.agents)))
    with pytest.raises(DatasetError, match=r"\['agents', 'delta_s'\].*delta_s=5 \(expected 10\)"):
        OfflineDataset.open(recorded, spec=other)


def _overwrite(root: Path, rel: str, offset: int, data: bytes) -> None:
    path = root / "chunks" / CHUNK / rel
    size = path.stat().st_size
    with open(path, "r+b") as fh:
        fh.seek(offset)
        fh.write(data)
    assert path.stat().st_size == size  # same size: the chunk.json size check cannot see it


NAN32 = struct.pack("<f", math.nan)
HOSTILE_CHUNKS = {
    "NaN global reward": ("transitions/next/reward.memmap", 0, NAN32,
                          r"\('next', 'reward'\) holds NaN or inf"),
    "inf observation": ("transitions/agents/observation.memmap", 8, struct.pack("<f", math.inf),
                        r"\('agents', 'observation'\) holds NaN or inf"),
    "NaN step reward": ("steps/agents/reward.memmap", 4, NAN32,
                        r"\('agents', 'reward'\) holds NaN or inf"),
    "zero executed green": ("transitions/agents/action.memmap", 0, struct.pack("<f", 0.0),
                            r"\('agents', 'action'\) holds a green shorter than 1 s"),
    "negative base green": ("transitions/agents/base_action.memmap", 4, struct.pack("<f", -3.0),
                            r"\('agents', 'base_action'\) holds a green"),
    "padding marked as a green": ("transitions/agents/phase_mask.memmap", 9, b"\x01",
                                  r"'phase_mask'\) disagrees with metadata field 'n_greens'"),
    "observation mask cut": ("transitions/agents/observation_mask.memmap", 3, b"\x00",
                             r"'observation_mask'\) disagrees with metadata field 'obs_dims'"),
    "trace start outside the steps": ("transitions/trace/start.memmap", 8,
                                      struct.pack("<q", 999), r"'start'/'length'\) do not index"),
    "negative cycle": ("transitions/cycle_s.memmap", 0, struct.pack("<f", -150.0),
                       r"\('cycle_s',\) holds a non-positive cycle"),
}


def test_chunk_with_out_of_range_values_is_refused_naming_the_field(damaged):
    chunk = damaged / "chunks" / CHUNK
    pristine = {rel: (chunk / rel).read_bytes() for rel, *_ in HOSTILE_CHUNKS.values()}
    problems = []
    for name, (rel, offset, data, pattern) in HOSTILE_CHUNKS.items():
        for r, content in pristine.items():
            (chunk / r).write_bytes(content)
        _overwrite(damaged, rel, offset, data)
        try:
            OfflineDataset.open(damaged).load()
        except DatasetError as err:
            if not re.search(f"{CHUNK}.*{pattern}", str(err)):
                problems.append(f"{name}: {err}")
        else:
            problems.append(f"{name}: accepted")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("changes, field", [({"transitions": "2"}, "'transitions'"),
                                            ({"steps": -1}, "'steps'"),
                                            ({"files": ["a"]}, "'files'")])
def test_hostile_chunk_json_is_refused_naming_the_field(damaged, changes, field):
    path = damaged / "chunks" / CHUNK / "chunk.json"
    info = json.loads(path.read_text())
    info.update(changes)
    path.write_text(json.dumps(info))
    ds = OfflineDataset.open(damaged)
    for call in (ds.load, ds.__len__):
        with pytest.raises(DatasetError, match=f"{CHUNK}.*{field}"):
            call()


def test_undamaged_copy_still_loads(damaged, recorded):
    """The damage above is what is refused: an intact copy loads and equals the original."""
    a, _ = OfflineDataset.open(damaged).load()
    b, _ = OfflineDataset.open(recorded).load()
    assert (a == b).all() and a.batch_size[0] == 2


# -- NES checkpoints ------------------------------------------------------------------------------

@pytest.mark.parametrize("text, needle", [
    ('{"config": {}, "sta', "unreadable"),
    ("\xff\xfe", "unreadable"),
    ('{"config": {}, "state": {"theta": [1, 2], "generation": 0, "queries": 0, '
     '"history": []}}', "'theta' must hold 14"),
    ('{"config": {}, "state": {"theta": "abc", "generation": 0, "queries": 0, "history": []}}',
     "unreadable"),
    ('{"config": {}, "state": {"generation": 0}}', "unreadable"),
])
def test_damaged_nes_checkpoint_is_refused_naming_it(plan, tmp_path, text, needle):
    from tsc_algos.nes import NESConfig, NESTrainer, make_evaluator

    (tmp_path / "checkpoint.json").write_bytes(text.encode("latin-1"))
    with pytest.raises(ValueError, match=needle) as err:
        NESTrainer(plan, make_evaluator("sequential", "arterial5"), NESConfig(), tmp_path)
    assert "checkpoint" in str(err.value)
