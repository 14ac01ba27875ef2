"""Property-based fuzzing (hypothesis) of the env's action input and of the plan code.

Actions: random dicts (wrong shapes, dtypes, strings, objects, NaN, inf, huge and negative
values, lists vs arrays, missing and extra agents) thrown at one live env (a 4-cycle window,
reused across examples). Each is either executed exactly as documented (the executed greens are
the projection of the clipped action onto the shared cycle: within the plan bounds, summing to
the cycle) or refused with ValueError (PlanError is one) *with the
simulation unchanged*; after a refusal the next valid step still works.

Plans: random vectors projected onto the shared cycle keep the bounds and the cycle exactly and
survive a JSON round trip; randomly mutated or truncated plan JSON either loads as a valid plan
or is refused with PlanError, never with another exception.
"""

from __future__ import annotations

import copy
import dataclasses
import json

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from tsc_env.env import CycleSignalEnv
from tsc_env.plan import PlanError, SignalPlan

LIVE = settings(max_examples=40, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
PLANS = settings(max_examples=60, deadline=None, derandomize=True,
                 suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module")
def live(arterial5):
    sc = dataclasses.replace(arterial5, end_s=arterial5.begin_s + 600, warmup_s=0)
    env = CycleSignalEnv(sc)
    env.reset(seed=0)
    yield env
    env.close()


# -- strategies -----------------------------------------------------------------------------------

FINITE = st.floats(allow_nan=False, allow_infinity=False)  # includes +-1.8e308, -0.0, tiny
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)
JUNK = st.one_of(st.none(), st.text(max_size=8), st.binary(max_size=8), st.booleans(),
                 st.complex_numbers(allow_nan=False, max_magnitude=1e3),
                 st.builds(object), st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))
# Python ints beyond float range are left out: they raise OverflowError in the env's validation
# (test_python_int_beyond_float_range_is_a_value_error below documents it).
INTS = st.integers(-(10**300), 10**300)


def good_value(n: int):
    """A well-formed action in any of the accepted forms (values may be far out of range)."""
    floats = st.sampled_from([np.float64, np.float32, np.float16])
    ints = st.sampled_from([np.int64, np.int32, np.int8, np.uint16])
    return st.one_of(
        hnp.arrays(np.float64, n, elements=st.floats(-300, 300)),            # plausible
        hnp.arrays(np.float64, n, elements=FINITE),                          # extreme, finite
        floats.flatmap(lambda dt: hnp.arrays(dt, n, elements=hnp.from_dtype(
            np.dtype(dt), allow_nan=False, allow_infinity=False))),          # other floats
        ints.flatmap(lambda dt: hnp.arrays(dt, n)),                          # integers
        st.lists(st.one_of(FINITE, INTS), min_size=n, max_size=n),           # a list
        st.lists(FINITE, min_size=n, max_size=n).map(tuple),                 # a tuple
    )


def bad_value(n: int):
    """An action that is wrong, or exotic."""
    return st.one_of(
        hnp.arrays(np.float64, n, elements=ANY_FLOAT),                       # NaN / inf
        hnp.arrays(np.float16, n),                                           # may hold inf
        st.integers(0, 8).filter(lambda k: k != n).flatmap(                  # wrong length
            lambda k: hnp.arrays(np.float64, k, elements=st.floats(0, 100))),
        hnp.arrays(np.float64, st.sampled_from([(n, 1), (1, n), (), (2, n)]),  # wrong shape
                   elements=st.floats(0, 100)),
        st.lists(st.one_of(FINITE, JUNK), min_size=n, max_size=n),           # mixed junk
        st.lists(st.text(max_size=4), min_size=n, max_size=n),               # strings
        JUNK,
    )


@st.composite
def action_dicts(draw, env):
    # every agent of the scenario (the live env always has them all when this is drawn): the
    # draws must not depend on the env's state, or hypothesis cannot replay an example
    agents = env.possible_agents
    n = {a: env.specs[a].n_greens for a in agents}
    mode = draw(st.sampled_from(["all good", "one bad", "all good", "any"]))
    if mode == "any":
        actions = {a: draw(st.one_of(good_value(n[a]), bad_value(n[a]))) for a in agents}
    else:
        actions = {a: draw(good_value(n[a])) for a in agents}
        if mode == "one bad":
            victim = draw(st.sampled_from(agents))
            actions[victim] = draw(bad_value(n[victim]))
    if draw(st.sampled_from(range(6))) == 5:  # an agent is missing (integers() favour 0)
        del actions[draw(st.sampled_from(sorted(actions)))]
    if draw(st.sampled_from(range(6))) == 5:  # an agent that does not exist
        actions[draw(st.one_of(st.sampled_from(["J9", "j1", " J1", ""]), st.integers()))] = \
            draw(good_value(2))
    return actions


# -- the oracle -----------------------------------------------------------------------------------

def expected(env, actions) -> str:
    """'valid' (must run), 'invalid' (must be refused) or 'either' (exotic input whose
    acceptance the docs leave open; only the invariants are checked)."""
    if set(actions) != set(env.agents):
        return "invalid"
    verdict = "valid"
    for a in env.agents:
        n, x = env.specs[a].n_greens, actions[a]
        if isinstance(x, np.ndarray) and x.dtype.kind in "iuf":
            values = x.astype(np.float64)
        elif isinstance(x, (list, tuple)) and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in x):
            if any(isinstance(v, int) and not -2**63 <= v < 2**63 for v in x):
                # numpy holds such ints as objects: refused as not numeric, or run as floats
                verdict = "either"
                continue
            values = np.array([float(v) for v in x])
        else:
            verdict = "either"
            continue
        if values.shape != (n,) or not np.all(np.isfinite(values)):
            return "invalid"
    return verdict


def snapshot(env):
    """Everything a refused action must leave as it was."""
    conn = env.simulation.conn  # SUMO itself (in the run's child process)
    tl = conn.trafficlight
    return (env.time_s, conn.simulation.getTime(), conn.vehicle.getIDCount(),
            tuple(env.agents),
            tuple((tl.getProgram(t), tl.getPhase(t), tl.getNextSwitch(t))
                  for t in env.possible_agents))


def base_actions(env):
    return {a: env.base_plan[a].greens_s for a in env.agents}


def projected(env, agent, action) -> np.ndarray:
    """The greens the env must run for an accepted action: the action as float64 (the env's
    own conversion), clipped to the action space, projected onto the shared cycle."""
    x = np.asarray(action).astype(np.float64)
    space = env.action_space(agent)
    return env.base_plan[agent].project(np.clip(x, space.low, space.high), env.cycle_s)


def assert_executed_within_bounds(env, infos, t0, actions):
    for a, info in infos.items():
        prog = env.base_plan[a]
        g = np.asarray(info["greens"], dtype=np.float64)
        assert g.shape == (prog.n_greens,)
        np.testing.assert_array_equal(g, projected(env, a, actions[a]), err_msg=a)
        assert np.all(g == np.round(g)), (a, g)
        assert np.all(g >= prog.min_green_s) and np.all(g <= prog.max_green_s), (a, g)
        assert g.sum() + prog.lost_time_s == env.cycle_s, (a, g)
        assert info["time_s"] == t0 and info["cycle_s"] == env.cycle_s
    if env.agents:
        assert env.time_s == t0 + env.cycle_s


@LIVE
@given(data=st.data())
def test_random_actions_run_within_bounds_or_leave_the_simulation_untouched(live, data):
    env = live
    seed = data.draw(st.integers(0, 3))
    if not env.agents:
        env.reset(seed=seed)
    actions = data.draw(action_dicts(env))
    verdict = expected(env, actions)
    before, t0 = snapshot(env), env.time_s
    try:
        _, rewards, _, _, infos = env.step(actions)
    except ValueError as err:  # PlanError is a ValueError
        event(f"{verdict} input: refused")
        assert verdict != "valid", f"a valid action was refused: {err}"
        assert snapshot(env) == before
        assert str(err)
        base = base_actions(env)
        _, _, _, _, infos = env.step(base)  # the next valid step still works
        assert_executed_within_bounds(env, infos, t0, base)
        return
    event(f"{verdict} input: executed")
    assert verdict != "invalid", f"an invalid action ran: {actions!r}"
    assert_executed_within_bounds(env, infos, t0, actions)
    assert all(np.isfinite(r) for r in rewards.values())


def test_python_int_beyond_float_range_is_a_value_error(live):
    """An int too large for a float is refused as a ValueError naming the agent."""
    env = live
    if not env.agents:
        env.reset(seed=0)
    before = snapshot(env)
    bad = base_actions(env) | {"J2": [10**400, 1, 1]}
    with pytest.raises(ValueError, match="agent 'J2'"):
        env.step(bad)
    assert snapshot(env) == before


# -- plans ----------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def plan(arterial5):
    return arterial5.current_plan()


def assert_valid_plan(p: SignalPlan, cycle_s: int | None = None) -> None:
    for prog in p:
        g = np.asarray(prog.greens_s)
        assert np.all(np.asarray(prog.min_green_s) <= g) and np.all(g <= prog.max_green_s)
        if cycle_s is not None:
            assert prog.cycle_s == cycle_s
    back = SignalPlan.from_json(p.to_json())
    assert back == p and back.to_dict() == p.to_dict()


@PLANS
@given(data=st.data())
def test_projected_vectors_keep_bounds_and_cycle_exactly(plan, data):
    lo_c, hi_c = plan.shared_cycle_range_s
    cycle = data.draw(st.integers(lo_c, hi_c))
    n = len(plan.to_vector())
    theta = data.draw(st.one_of(
        hnp.arrays(np.float64, n, elements=st.floats(-500, 500)),
        hnp.arrays(np.float64, n, elements=FINITE),
        hnp.arrays(np.float64, n, elements=st.integers(-10**6, 10**6))))
    new = plan.with_vector(theta, cycle)
    assert new.shared_cycle_s == cycle
    assert_valid_plan(new, cycle)
    assert new.with_vector(new.to_vector(), cycle) == new  # feasible points are fixed points
    assert new.with_vector(new.to_vector()) == new


@PLANS
@given(data=st.data())
def test_non_finite_vectors_and_infeasible_cycles_are_plan_errors(plan, data):
    lo_c, hi_c = plan.shared_cycle_range_s
    n = len(plan.to_vector())
    theta = data.draw(hnp.arrays(np.float64, n, elements=ANY_FLOAT))
    cycle = data.draw(st.one_of(st.integers(lo_c, hi_c), st.integers(-10**6, lo_c - 1),
                                st.integers(hi_c + 1, 10**6)))
    bad = not np.all(np.isfinite(theta)) or not lo_c <= cycle <= hi_c
    assume(bad)
    with pytest.raises(PlanError):
        plan.with_vector(theta, cycle)


JSON_VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-(10**30), 10**30), ANY_FLOAT,
              st.text(max_size=12)),
    lambda inner: st.one_of(st.lists(inner, max_size=3),
                            st.dictionaries(st.text(max_size=8), inner, max_size=3)),
    max_leaves=6)


def _paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, (*prefix, i))


@PLANS
@given(data=st.data())
def test_mutated_plan_json_loads_valid_or_is_a_plan_error(plan, data):
    d = json.loads(plan.to_json())
    mutant = copy.deepcopy(d)
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(sorted(_paths(mutant), key=repr)[1:] or [()]))
        parent = mutant
        for key in path[:-1]:
            parent = parent[key]
        how = data.draw(st.sampled_from(["replace", "delete", "duplicate"]))
        if how == "replace":
            parent[path[-1]] = data.draw(JSON_VALUES)
        elif how == "delete":
            del parent[path[-1]]
        elif isinstance(parent, list):
            parent.append(copy.deepcopy(parent[path[-1]]))
        if not isinstance(mutant, dict):
            break
    text = json.dumps(mutant)
    if data.draw(st.booleans()):
        text = text[: data.draw(st.integers(0, len(text)))]
    try:
        loaded = SignalPlan.from_json(text)
    except PlanError as err:
        assert str(err)
        return
    assert_valid_plan(loaded)


@PLANS
@given(text=st.one_of(st.text(max_size=200), st.binary(max_size=200).map(
    lambda b: b.decode("latin-1"))))
def test_arbitrary_text_is_a_plan_error(text):
    with pytest.raises(PlanError):
        SignalPlan.from_json(text)
