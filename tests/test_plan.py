"""SignalPlan and IntersectionProgram: projection, rounding, validation, serialization, SUMO export.

Property tests compare the module against independent solvers written here (an exact sort-based
capped-simplex projection and a greedy exact integer projection), so a wrong answer cannot pass by
agreeing with itself.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import json
import pickle
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from tsc_env.network import read_programs
from tsc_env.plan import (
    PLAN_FORMAT,
    IntersectionProgram,
    Phase,
    PlanError,
    SignalPlan,
    project_capped_simplex,
    round_preserving_sum,
)
from tsc_env.scenarios import get_scenario
from tsc_env.simulation import sumo_binary

PROPS = settings(derandomize=True, max_examples=200, deadline=None)


# ---------------------------------------------------------------------------------------------
# Independent reference solvers
# ---------------------------------------------------------------------------------------------
def exact_capped_simplex(x, lo, hi, total):
    """Exact projection onto {sum y = total, lo <= y <= hi} by sorting the breakpoints of the
    piecewise-linear, non-increasing s(tau) = sum clip(x - tau, lo, hi) and interpolating."""
    x, lo, hi = (np.asarray(a, dtype=float) for a in (x, lo, hi))

    def s(tau):
        return float(np.clip(x - tau, lo, hi).sum())

    bps = np.unique(np.concatenate([x - hi, x - lo]))
    if total >= s(bps[0]):  # every component at hi (up to float rounding of total)
        return np.clip(x - bps[0], lo, hi)
    if total <= s(bps[-1]):  # every component at lo
        return np.clip(x - bps[-1], lo, hi)
    for a, b in itertools.pairwise(bps):
        sa, sb = s(a), s(b)
        if sa >= total >= sb:
            tau = a if sa == sb else a + (sa - total) / (sa - sb) * (b - a)
            return np.clip(x - tau, lo, hi)
    raise AssertionError("unreachable: s is continuous and non-increasing")


def exact_integer_projection_cost(x, lo, hi, total):
    """min sum (g - x)^2 over integer g with sum g = total, lo <= g <= hi.

    Separable convex objective with one sum constraint: starting from lo, repeatedly adding one
    second where the marginal cost 2 (g_i - x_i) + 1 is smallest is exact."""
    x = np.asarray(x, dtype=float)
    g = np.asarray(lo, dtype=float).copy()
    hi = np.asarray(hi, dtype=float)
    for _ in range(int(total - g.sum())):
        marginal = np.where(g < hi, 2.0 * (g - x) + 1.0, np.inf)
        g[int(np.argmin(marginal))] += 1
    return float(((g - x) ** 2).sum())


# ---------------------------------------------------------------------------------------------
# Builders and hypothesis strategies
# ---------------------------------------------------------------------------------------------
def two_phase(tls_id="A", greens=(10, 10), lo=(5, 5), hi=(20, 20), **overrides):
    """A small valid program: G1, yellow 3, G2, yellow 3 (lost time 6 s)."""
    kw = dict(tls_id=tls_id,
              phases=(Phase("Gr", greens[0]), Phase("yr", 3), Phase("rG", greens[1]),
                      Phase("ry", 3)),
              green_indices=(0, 2), min_green_s=tuple(lo), max_green_s=tuple(hi))
    kw.update(overrides)
    return IntersectionProgram(**kw)


@st.composite
def programs(draw, tls_id=None):
    """Random valid programs: 1..6 greens, integer bounds (possibly min == max), 0..2 transition
    phases of 0..6 s after each green."""
    n = draw(st.integers(1, 6))
    phases, greens, lo, hi = [], [], [], []
    for i in range(n):
        a = draw(st.integers(1, 30))
        b = draw(st.integers(a, a + 100))
        greens.append(len(phases))
        phases.append(Phase("".join("G" if k == i else "r" for k in range(n)),
                            draw(st.integers(a, b))))
        for j, d in enumerate(draw(st.lists(st.integers(0, 6), max_size=2))):
            ch = "y" if j == 0 else "r"
            phases.append(Phase("".join(ch if k == i else "r" for k in range(n)), d))
        lo.append(a)
        hi.append(b)
    name = tls_id if tls_id is not None else f"J{draw(st.integers(0, 999))}"
    return IntersectionProgram(name, tuple(phases), tuple(greens), tuple(lo), tuple(hi))


def request_value():
    """A requested green: plausible, far out of range, negative, or integral."""
    return st.one_of(st.floats(-50, 200, allow_nan=False),
                     st.floats(-1e9, 1e9, allow_nan=False),
                     st.integers(-10_000, 10_000))


@st.composite
def program_request_cycle(draw):
    prog = draw(programs())
    request = draw(st.lists(request_value(), min_size=prog.n_greens, max_size=prog.n_greens))
    lo_c, hi_c = prog.cycle_range_s
    return prog, np.asarray(request, dtype=float), draw(st.integers(lo_c, hi_c))


@st.composite
def plans(draw):
    n = draw(st.integers(1, 4))
    return SignalPlan(tuple(draw(programs(tls_id=f"J{k}")) for k in range(n)),
                      {"note": draw(st.text(max_size=5))})


@st.composite
def capped_simplex_case(draw):
    n = draw(st.integers(1, 8))
    lo = np.array(draw(st.lists(st.floats(-100, 100), min_size=n, max_size=n)))
    width = np.array(draw(st.lists(st.floats(0, 100), min_size=n, max_size=n)))
    hi = lo + width
    x = np.array(draw(st.lists(st.floats(-1e4, 1e4), min_size=n, max_size=n)))
    frac = draw(st.floats(0, 1))
    return x, lo, hi, float(lo.sum() + frac * (hi.sum() - lo.sum()))


def check_feasible_integer(g, prog, cycle_s):
    """g is an integer vector, within prog's bounds, summing to cycle_s - L."""
    g = np.asarray(g)
    assert g.shape == (prog.n_greens,)
    assert np.all(g == np.round(g)), g
    assert int(g.sum()) == cycle_s - prog.lost_time_s
    assert np.all(g >= np.asarray(prog.min_green_s)) and np.all(g <= np.asarray(prog.max_green_s))


# ---------------------------------------------------------------------------------------------
# 1. project_capped_simplex
# ---------------------------------------------------------------------------------------------
@PROPS
@given(capped_simplex_case())
def test_capped_simplex_is_the_euclidean_projection(case):
    """The result meets the sum and the bounds and equals the exact sort-based projection."""
    x, lo, hi, total = case
    y = project_capped_simplex(x, lo, hi, total)
    assert abs(y.sum() - total) <= 1e-6
    assert np.all(y >= lo - 1e-9) and np.all(y <= hi + 1e-9)
    np.testing.assert_allclose(y, exact_capped_simplex(x, lo, hi, total), atol=1e-6)


@PROPS
@given(capped_simplex_case())
def test_capped_simplex_kkt(case):
    """KKT: some common shift tau gives y = clip(x - tau, lo, hi): interior components need
    tau = x - y, components at lo need tau >= x - lo, at hi need tau <= x - hi."""
    x, lo, hi, total = case
    y = project_capped_simplex(x, lo, hi, total)
    eps = 1e-6
    at_lo, at_hi = y <= lo + eps, y >= hi - eps
    inner = ~at_lo & ~at_hi
    lower = max([-np.inf, *(x - lo)[at_lo & ~at_hi], *(x - y)[inner]])
    upper = min([np.inf, *(x - hi)[at_hi & ~at_lo], *(x - y)[inner]])
    assert lower <= upper + 1e-6, (lower, upper)


def test_capped_simplex_worked_examples():
    """Hand-solved: x = (0, 10, 30) in [5, 20] with total 30 -> tau = 5 -> (5, 5, 20);
    x = (10, 14) in [1, 100] with total 20 -> tau = 2 -> (8, 12)."""
    y = project_capped_simplex(np.array([0.0, 10.0, 30.0]), np.full(3, 5.0), np.full(3, 20.0), 30.0)
    np.testing.assert_allclose(y, [5.0, 5.0, 20.0], atol=1e-9)
    y = project_capped_simplex(np.array([10.0, 14.0]), np.full(2, 1.0), np.full(2, 100.0), 20.0)
    np.testing.assert_allclose(y, [8.0, 12.0], atol=1e-9)


@pytest.mark.parametrize("total", [9.0, 40.5, -1.0, 1e6])
def test_capped_simplex_infeasible_total_raises(total):
    """A total outside [sum lo, sum hi] = [10, 40] is a PlanError, not a silent clip."""
    with pytest.raises(PlanError, match="outside"):
        project_capped_simplex(np.array([1.0, 2.0]), np.full(2, 5.0), np.full(2, 20.0), total)


# ---------------------------------------------------------------------------------------------
# 2. round_preserving_sum and IntersectionProgram.project
# ---------------------------------------------------------------------------------------------
@PROPS
@given(program_request_cycle())
def test_round_preserving_sum_keeps_sum_and_bounds(case):
    """Rounding the continuous projection: integers, same integer sum, bounds, each within 1 s."""
    prog, x, cycle = case
    lo, hi = np.asarray(prog.min_green_s, float), np.asarray(prog.max_green_s, float)
    total = cycle - prog.lost_time_s
    y = project_capped_simplex(x, lo, hi, float(total))
    g = round_preserving_sum(y, lo, hi)
    assert np.all(g == np.round(g))
    assert int(g.sum()) == total
    assert np.all(g >= lo) and np.all(g <= hi)
    assert np.all(np.abs(g - y) < 1.0 + 1e-9)


@PROPS
@given(program_request_cycle())
def test_project_is_feasible_and_closest_integer_point(case):
    """project(greens, C): integer, sum C - L, within bounds, and no feasible integer vector is
    closer to the request (checked against the greedy exact integer solver)."""
    prog, x, cycle = case
    g = prog.project(x, cycle)
    check_feasible_integer(g, prog, cycle)
    best = exact_integer_projection_cost(x, prog.min_green_s, prog.max_green_s,
                                         cycle - prog.lost_time_s)
    cost = float(((g - x) ** 2).sum())
    assert cost <= best * (1 + 1e-9) + 1e-6, (g, cost, best)
    prog.with_greens(g)  # accepted by validation


@PROPS
@given(programs(), st.data())
def test_project_is_idempotent_on_feasible_integer_vectors(prog, data):
    """An already feasible integer vector is returned unchanged for its own cycle."""
    g = np.array([data.draw(st.integers(a, b)) for a, b in zip(prog.min_green_s,
                                                               prog.max_green_s)], dtype=float)
    cycle = int(g.sum()) + prog.lost_time_s
    np.testing.assert_array_equal(prog.project(g, cycle), g)
    np.testing.assert_array_equal(prog.project(prog.greens_s, prog.cycle_s), prog.greens_s)
    again = prog.project(prog.project(g * 1.7 - 3, cycle), cycle)
    np.testing.assert_array_equal(again, prog.project(g * 1.7 - 3, cycle))


@PROPS
@given(programs(), st.lists(request_value(), min_size=6, max_size=6))
def test_project_without_cycle_clips_and_rounds(prog, request):
    """cycle_s=None: each green rounded and clipped to its bounds independently."""
    x = np.asarray(request[:prog.n_greens], dtype=float)
    g = prog.project(x)
    np.testing.assert_array_equal(g, np.clip(np.round(x), prog.min_green_s, prog.max_green_s))


@pytest.mark.parametrize("delta", [-1, -50, 1, 1000])
def test_project_infeasible_cycle_names_intersection_and_range(delta):
    """A cycle outside [sum min + L, sum max + L] = [16, 46] raises PlanError naming both."""
    prog = two_phase("J7")
    lo_c, hi_c = prog.cycle_range_s
    assert (lo_c, hi_c) == (16, 46)
    cycle = lo_c + delta if delta < 0 else hi_c + delta
    with pytest.raises(PlanError) as err:
        prog.project([10, 10], cycle)
    msg = str(err.value)
    assert "'J7'" in msg and "[16, 46]" in msg and str(cycle) in msg


@pytest.mark.parametrize("request_", [[1.0], [1.0, 2.0, 3.0], [np.nan, 1.0], [np.inf, 1.0]])
def test_project_rejects_bad_requests(request_):
    """Wrong length or non-finite greens are PlanErrors naming the intersection."""
    with pytest.raises(PlanError, match="'J7'"):
        two_phase("J7").project(request_, 26)


def test_project_rejects_non_integer_cycle():
    """Integer greens cannot make a 26.5-s cycle; that must be an error, not a silent rounding."""
    with pytest.raises(PlanError):
        two_phase().project([10, 10], 26.5)


# ---------------------------------------------------------------------------------------------
# 3. IntersectionProgram construction errors
# ---------------------------------------------------------------------------------------------
BAD_PROGRAMS = {
    "green above max": (dict(greens=(30, 10)), ["green 0", "30", "[5, 20]"]),
    "green below min": (dict(greens=(10, 2)), ["green 1", "2", "[5, 20]"]),
    "no greens": (dict(green_indices=(), min_green_s=(), max_green_s=()), ["no green phase"]),
    "starts with transition": (dict(phases=(Phase("yr", 3), Phase("Gr", 10), Phase("yr", 3),
                                            Phase("rG", 10)), green_indices=(1, 3)),
                               ["start with a green"]),
    "min above max": (dict(lo=(25, 5)), ["[25, 20]"]),
    "min zero": (dict(lo=(0, 5)), ["[0, 20]"]),
    "bound count": (dict(min_green_s=(5,)), ["1 min"]),
    "indices not increasing": (dict(green_indices=(2, 0)), ["(2, 0)"]),
    "index out of range": (dict(green_indices=(0, 9)), ["(0, 9)"]),
    "fractional green": (dict(greens=(10.5, 10)), ["phase 0", "10.5"]),
    "fractional transition": (dict(phases=(Phase("Gr", 10), Phase("yr", 2.5), Phase("rG", 10),
                                           Phase("ry", 3))), ["phase 1", "2.5"]),
    "negative transition": (dict(phases=(Phase("Gr", 10), Phase("yr", -1), Phase("rG", 10),
                                         Phase("ry", 3))), ["phase 1", "-1"]),
}


@pytest.mark.parametrize("case", sorted(BAD_PROGRAMS))
def test_program_construction_errors(case):
    """Each invalid program is refused with a PlanError naming the intersection and the value."""
    kw, needles = BAD_PROGRAMS[case]
    with pytest.raises(PlanError) as err:
        two_phase("X9", **kw)
    msg = str(err.value)
    assert "intersection 'X9'" in msg
    for needle in needles:
        assert needle in msg, (needle, msg)


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_program_non_finite_duration_is_plan_error(bad):
    with pytest.raises(PlanError, match="'X9'"):
        two_phase("X9", greens=(bad, 10))


def test_program_non_integer_bound_is_plan_error():
    with pytest.raises(PlanError, match=r"5\.5"):
        two_phase("X9", lo=(5.5, 5))


def test_program_derived_quantities():
    """greens, lost time, cycle, range and transitions of the hand-built program."""
    p = two_phase(greens=(12, 9))
    assert p.greens_s == (12, 9) and p.lost_time_s == 6 and p.cycle_s == 27
    assert p.transitions_after(0) == (Phase("yr", 3),)
    assert p.transitions_after(1) == (Phase("ry", 3),)
    q = p.with_greens([7, 20])
    assert q.greens_s == (7, 20) and p.greens_s == (12, 9)  # immutable
    assert [ph.state for ph in q.phases] == [ph.state for ph in p.phases]
    for bad in ([7], [7.5, 20], [4, 20], [7, 21]):
        with pytest.raises(PlanError):
            p.with_greens(bad)



def test_cached_derived_quantities_leave_identity_alone():
    """greens_s, lost_time_s, cycle_s and phase_ends_s are cached on the frozen program: a
    program read before and one never read are equal, hash alike, repr, replace, pickle and JSON
    alike, and the pickle holds only the fields (the caches are rebuilt after loading)."""
    read, fresh = two_phase(greens=(12, 9)), two_phase(greens=(12, 9))
    assert (read.cycle_s, read.lost_time_s, read.greens_s) == (27, 6, (12, 9))
    assert read.phase_ends_s == (12, 15, 24, 27)
    assert read == fresh and hash(read) == hash(fresh) and repr(read) == repr(fresh)
    assert pickle.dumps(read) == pickle.dumps(fresh)
    loaded = pickle.loads(pickle.dumps(read))
    assert loaded == read and "cycle_s" not in vars(loaded) and loaded.cycle_s == 27
    assert copy.deepcopy(read) == read and read.to_dict() == fresh.to_dict()
    changed = dataclasses.replace(read, phases=(Phase("Gr", 20), *read.phases[1:]))
    assert changed.greens_s == (20, 9) and changed.cycle_s == 35 and read.cycle_s == 27

# ---------------------------------------------------------------------------------------------
# 4. SignalPlan: vectors, greens, JSON
# ---------------------------------------------------------------------------------------------
@PROPS
@given(plans())
def test_vector_round_trip(plan):
    """to_vector -> split_vector -> with_vector reproduces the plan, bounds line up."""
    theta = plan.to_vector()
    assert theta.size == sum(plan.n_greens)
    parts = plan.split_vector(theta)
    assert list(parts) == list(plan.tls_ids)
    for p in plan:
        np.testing.assert_array_equal(parts[p.tls_id], p.greens_s)
    assert plan.with_vector(theta) == plan
    lo, hi = plan.bounds_vector()
    assert np.all(lo <= theta) and np.all(theta <= hi)


@PROPS
@given(plans(), st.data())
def test_with_vector_shared_cycle(plan, data):
    """with_vector(theta, C) puts every intersection on cycle C, for any C they can all run."""
    lo_c, hi_c = plan.shared_cycle_range_s
    assume(lo_c <= hi_c)
    cycle = data.draw(st.integers(lo_c, hi_c))
    theta = np.asarray(data.draw(st.lists(request_value(), min_size=len(plan.to_vector()),
                                          max_size=len(plan.to_vector()))), dtype=float)
    new = plan.with_vector(theta, cycle)
    assert new.shared_cycle_s == cycle
    assert new.tls_ids == plan.tls_ids
    for p, q in zip(plan, new):
        assert q.lost_time_s == p.lost_time_s and q.green_indices == p.green_indices
    assert plan.project(cycle).shared_cycle_s == cycle


@PROPS
@given(plans())
def test_json_round_trip_is_lossless(plan):
    """from_json(to_json(plan)) equals the plan, metadata included."""
    back = SignalPlan.from_json(plan.to_json())
    assert back == plan
    assert back.to_dict() == plan.to_dict()


@pytest.fixture(scope="module")
def a5():
    """arterial5's scenario and current plan."""
    sc = get_scenario("arterial5")
    return sc, sc.current_plan()


def test_save_load_round_trip(a5, tmp_path):
    """save() writes JSON that load() reads back equal; no temporary file is left behind."""
    _, plan = a5
    path = plan.save(tmp_path / "sub" / "plan.json")
    assert path.exists() and path.read_text().endswith("\n")
    assert json.loads(path.read_text())["format"] == PLAN_FORMAT
    back = SignalPlan.load(path)
    assert back == plan and back.metadata == plan.metadata
    assert [f.name for f in path.parent.iterdir()] == ["plan.json"]


def test_with_greens_and_ids_errors(a5):
    """Unknown ids, duplicate ids, an empty plan and a wrong-size vector are PlanErrors."""
    _, plan = a5
    with pytest.raises(PlanError, match="'J9'"):
        plan.with_greens({"J9": (10, 10)})
    with pytest.raises(PlanError, match="duplicate"):
        SignalPlan((plan["J3"], plan["J3"]))
    with pytest.raises(PlanError):
        SignalPlan(())
    with pytest.raises(PlanError, match="14 greens"):
        plan.split_vector(np.zeros(13))
    with pytest.raises(PlanError, match="whole seconds"):
        plan.with_vector(plan.to_vector() + 0.5)
    with pytest.raises(KeyError):
        plan["J9"]
    changed = plan.with_greens({"J3": (70, 69)})
    assert changed.greens["J3"] == (70, 69) and changed.greens["J4"] == plan.greens["J4"]


def test_project_without_shared_cycle_needs_cycle(a5):
    """A plan whose cycles differ cannot be projected onto 'its' cycle."""
    _, plan = a5
    mixed = plan.with_greens({"J3": (70, 60)})
    assert mixed.shared_cycle_s is None
    with pytest.raises(PlanError, match="cycle"):
        mixed.project()
    assert mixed.project(150).shared_cycle_s == 150
    assert plan.project() == plan


def _mutated(plan, mutate):
    d = json.loads(plan.to_json())
    mutate(d)
    return json.dumps(d)


def _set(path, value):
    def mutate(d):
        obj = d
        for key in path[:-1]:
            obj = obj[key]
        obj[path[-1]] = value
    return mutate


def _drop(path):
    def mutate(d):
        obj = d
        for key in path[:-1]:
            obj = obj[key]
        del obj[path[-1]]
    return mutate


P0 = ("intersections", 0)
BAD_JSON = {
    "format wrong": (_set(("format",), "tsc-plan/0"), ["'format'", "tsc-plan/0"]),
    "format missing": (_drop(("format",)), ["'format'"]),
    "intersections missing": (_drop(("intersections",)), ["'intersections'"]),
    "intersections not list": (_set(("intersections",), {"a": 1}), ["'intersections'"]),
    "tls_id missing": (_drop((*P0, "tls_id")), ["'tls_id'"]),
    "phases missing": (_drop((*P0, "phases")), ["'phases'", "'J1'"]),
    "green_indices missing": (_drop((*P0, "green_indices")), ["'green_indices'"]),
    "min missing": (_drop((*P0, "min_green_s")), ["'min_green_s'"]),
    "max missing": (_drop((*P0, "max_green_s")), ["'max_green_s'"]),
    "duration missing": (_drop((*P0, "phases", 0, "duration_s")), ["'duration_s'"]),
    "duration fractional": (_set((*P0, "phases", 0, "duration_s"), 12.5), ["phase", "12.5"]),
    "duration string": (_set((*P0, "phases", 0, "duration_s"), "12"), ["phase", "'12'"]),
    "duration bool": (_set((*P0, "phases", 1, "duration_s"), True), ["phase", "True"]),
    "min fractional": (_set((*P0, "min_green_s", 2), 9.5), ["min_green_s", "9.5"]),
    "max string": (_set((*P0, "max_green_s", 0), "120"), ["max_green_s", "'120'"]),
    "phases not list": (_set((*P0, "phases"), 5), ["'J1'"]),
    "green out of bounds": (_set((*P0, "phases", 0, "duration_s"), 200), ["'J1'", "200"]),
}


@pytest.mark.parametrize("case", sorted(BAD_JSON))
def test_from_json_errors_name_the_field(a5, case):
    """Malformed plan JSON is a PlanError that names the offending field and value."""
    _, plan = a5
    mutate, needles = BAD_JSON[case]
    with pytest.raises(PlanError) as err:
        SignalPlan.from_json(_mutated(plan, mutate))
    for needle in needles:
        assert needle in str(err.value), (needle, str(err.value))


@pytest.mark.parametrize("text,needle", [("{not json", "malformed"), ("[1, 2]", "JSON object"),
                                         ("", "malformed"), ("null", "JSON object")])
def test_from_json_not_a_plan(text, needle):
    with pytest.raises(PlanError, match=needle):
        SignalPlan.from_json(text)


# Malformed fields that once escaped as TypeError/AttributeError/OverflowError or were truncated.
MORE_MALFORMED_JSON = {
    "metadata null": _set(("metadata",), None),
    "program not an object": _set(("intersections",), [5]),
    "green index not a number": _set((*P0, "green_indices", 0), "x"),
    "duration Infinity": _set((*P0, "phases", 0, "duration_s"), float("inf")),
    "green index fractional": _set((*P0, "green_indices", 1), 2.7),
}


@pytest.mark.parametrize("case", sorted(MORE_MALFORMED_JSON))
def test_from_json_more_malformed_fields(a5, case):
    _, plan = a5
    with pytest.raises(PlanError):
        SignalPlan.from_json(_mutated(plan, MORE_MALFORMED_JSON[case]))


# ---------------------------------------------------------------------------------------------
# 5. SUMO additional file
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("align", [0, 63000, 63007, 149, -5])
def test_sumo_additional_matches_plan(a5, align, tmp_path):
    """One static tlLogic per intersection; phases, states, durations as in the plan;
    offset = align_to_s mod cycle; write_sumo_additional writes the same text."""
    _, plan = a5
    plan = plan.with_vector(plan.to_vector() + np.arange(14) % 3 - 1, 147)
    text = plan.to_sumo_additional(program_id="nes", align_to_s=align)
    root = ET.fromstring(text.encode())
    assert root.tag == "additional"
    logics = root.findall("tlLogic")
    assert [t.get("id") for t in logics] == list(plan.tls_ids)
    for t, p in zip(logics, plan):
        assert t.get("type") == "static" and t.get("programID") == "nes"
        assert int(t.get("offset")) == align % 147 == align % p.cycle_s
        got = [(ph.get("state"), int(ph.get("duration"))) for ph in t.findall("phase")]
        assert got == [(ph.state, ph.duration_s) for ph in p.phases]
    path = plan.write_sumo_additional(tmp_path / "p.add.xml", "nes", align)
    assert path.read_text() == text


def test_sumo_additional_escapes_ids():
    """Ids with XML metacharacters survive the round trip through an XML parser."""
    plan = SignalPlan((two_phase('a"<&>\'b'),))
    t = ET.fromstring(plan.to_sumo_additional().encode()).find("tlLogic")
    assert t.get("id") == 'a"<&>\'b'


# ---------------------------------------------------------------------------------------------
# 6. The current plan from the net; read_programs options
# ---------------------------------------------------------------------------------------------
def test_arterial5_current_plan(a5):
    """Five intersections J1..J5 with 5, 3, 2, 2, 2 greens, bounds [10, 120], one 150-s cycle."""
    _, plan = a5
    assert plan.tls_ids == ("J1", "J2", "J3", "J4", "J5")
    assert plan.n_greens == (5, 3, 2, 2, 2)
    assert plan.shared_cycle_s == 150
    for p in plan:
        assert set(p.min_green_s) == {10} and set(p.max_green_s) == {120}
        assert all(10 <= g <= 120 for g in p.greens_s)
        assert p.phases[0].state == p.phases[p.green_indices[0]].state
        assert all("y" not in p.phases[i].state for i in p.green_indices)
    assert plan.greens["J1"] == (12, 14, 56, 32, 14) and plan["J1"].lost_time_s == 22
    assert plan.greens["J3"] == (80, 59) and plan["J3"].lost_time_s == 11


@pytest.fixture(scope="module")
def net_file(a5):
    return a5[0].files().net_file


def test_read_programs_widens_bounds(net_file):
    """min_green_s above a current green (J1: 12 and 14 s) is lowered to that green; a
    max_green_s below one (J3: 80 s) is raised to it; others keep the requested bound."""
    progs = {p.tls_id: p for p in read_programs(net_file, min_green_s=20, max_green_s=70)}
    assert progs["J1"].min_green_s == (12, 14, 20, 20, 14)
    assert progs["J1"].max_green_s == (70,) * 5
    assert progs["J3"].max_green_s == (80, 70)
    for p in progs.values():
        assert all(a <= g <= b for a, g, b in zip(p.min_green_s, p.greens_s, p.max_green_s))


def test_read_programs_per_light_overrides(net_file):
    """Per-light values and lists override the default; a list of the wrong length is refused."""
    progs = {p.tls_id: p for p in read_programs(
        net_file, min_green_s={"J3": [15, 25], "J2": 11}, max_green_s={"J5": [90, 100]})}
    assert progs["J3"].min_green_s == (15, 25)
    assert progs["J2"].min_green_s == (11, 11, 11)
    assert progs["J1"].min_green_s == (5,) * 5  # module default
    assert progs["J5"].max_green_s == (90, 100) and progs["J4"].max_green_s == (120, 120)
    with pytest.raises(PlanError, match="'J3'"):
        read_programs(net_file, min_green_s={"J3": [15, 25, 30]})


def test_read_programs_order_and_unknown_id(net_file):
    """tls_ids selects and orders the lights; an unknown id is a PlanError naming it."""
    assert [p.tls_id for p in read_programs(net_file, tls_ids=["J4", "J2"])] == ["J4", "J2"]
    with pytest.raises(PlanError, match="'nope'"):
        read_programs(net_file, tls_ids=["J1", "nope"])


def test_read_programs_green_phase_override(net_file):
    """green_phases picks the greens and rotates the program to start at the first of them:
    J1 without its leading protected left (raw phase 0, now part of the last transition)."""
    (p,) = read_programs(net_file, tls_ids=["J1"], green_phases={"J1": [10, 2, 4, 7]})
    assert p.n_greens == 4 and p.green_indices == (0, 2, 5, 8)
    assert p.greens_s == (14, 56, 32, 14)
    assert p.phases[0].state == "rrrrrrrrrrGGGG"
    assert p.cycle_s == 150 and p.lost_time_s == 34
    assert p.transitions_after(3)[-2:] == (Phase("rrrrrrGrrrrrrG", 12), Phase("rrrrrryrrrrrrG", 3))
    with pytest.raises(PlanError, match="'J1'"):
        read_programs(net_file, tls_ids=["J1"], green_phases={"J1": [0, 13]})
    with pytest.raises(PlanError, match="'J1'"):
        read_programs(net_file, tls_ids=["J1"], green_phases={"J1": []})


# ---------------------------------------------------------------------------------------------
# 7. Plain SUMO loads and runs the exported plan unchanged
# ---------------------------------------------------------------------------------------------
def test_plain_sumo_runs_exported_plan(a5, net_file, tmp_path):
    """`sumo -a plan.add.xml` loads the plan (cycle 130, so the offset is 63000 % 130 = 80) and
    runs it exactly: every light's state at every second of two cycles from 63000 is the plan's
    phase at (t - 63000) mod 130, under the exported program id."""
    _, plan = a5
    cycle, align = 130, 63000
    theta = plan.to_vector() + np.array([3, -2, 5, 1, -7, 4, 4, 4, 9, -9, 0, 0, -30, 30])
    new = plan.with_vector(theta, cycle)
    assert new.shared_cycle_s == cycle and new != plan.project(cycle)
    add = new.write_sumo_additional(tmp_path / "p.add.xml", align_to_s=align)
    events = tmp_path / "events.add.xml"
    events.write_text("<additional>" + "".join(
        f'<timedEvent type="SaveTLSStates" source="{t}" dest="{tmp_path / (t + ".xml")}"/>'
        for t in new.tls_ids) + "</additional>")
    proc = subprocess.run([sumo_binary("sumo"), "-n", net_file, "-a", f"{add},{events}",
                           "--begin", str(align), "--end", str(align + 2 * cycle),
                           "--no-step-log", "true"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    for p in new:
        expected = [ph.state for ph in p.phases for _ in range(ph.duration_s)]
        assert len(expected) == cycle
        rows = ET.parse(tmp_path / f"{p.tls_id}.xml").getroot().findall("tlsState")
        assert len(rows) >= 2 * cycle
        for row in rows[:2 * cycle]:
            t = round(float(row.get("time")))
            assert row.get("programID") == "tsc"
            assert row.get("state") == expected[(t - align) % cycle], (p.tls_id, t)
