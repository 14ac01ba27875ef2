"""The exact capped-simplex projection and its rounding to whole seconds.

:func:`~tsc_env.plan.projection.project_whole_seconds` must give, for every request, the integers
that rounding the old 200-step bisection gave (every plan, every env step and every recorded run
depends on them), while taking the exact projection's fast path for ordinary requests. The
reference below is that bisection as it was, written out here so that the comparison does not
depend on the module's own copy.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tsc_env.plan import PlanError, project_capped_simplex, project_whole_seconds
from tsc_env.plan import projection as projection_module
from tsc_env.plan.projection import round_preserving_sum

PROPS = settings(derandomize=True, max_examples=300, deadline=None)


def bisection_before(x, lo, hi, total):
    """The projection of tsc_env.plan.projection before the exact one (verbatim)."""
    if not lo.sum() - 1e-9 <= total <= hi.sum() + 1e-9:
        raise PlanError(f"sum {total} outside [{lo.sum()}, {hi.sum()}]")
    x = np.asarray(x, dtype=float)
    if x.size:
        with np.errstate(over="ignore", invalid="ignore"):
            x = np.clip(x - np.sort(x)[x.size // 2], -1e300, 1e300)
    left, right = float(np.min(x - hi)), float(np.max(x - lo))
    for _ in range(200):
        tau = 0.5 * (left + right)
        if np.clip(x - tau, lo, hi).sum() > total:
            left = tau
        else:
            right = tau
        if right - left < 1e-12:
            break
    return np.clip(x - 0.5 * (left + right), lo, hi)


def rounded_before(x, lo, hi, total: int) -> np.ndarray:
    """What IntersectionProgram.project returned before the exact projection."""
    return round_preserving_sum(bisection_before(x, lo, hi, float(total)), lo, hi, total)


REQUEST_KINDS = ("float32", "integer", "half", "third", "equal_share", "wide", "shares")


def random_case(rng: np.random.Generator, kind: str):
    """Integer bounds like a plan's, a reachable integer total and a request of ``kind``."""
    n = int(rng.integers(1, 9))
    lo = rng.integers(1, 20, n).astype(float)
    hi = lo + rng.integers(0, 100, n)
    total = int(rng.integers(lo.sum(), hi.sum() + 1))
    if kind == "float32":  # what an RL policy sends (the env clips to the bounds first)
        x = rng.uniform(lo, hi).astype(np.float32).astype(float)
    elif kind == "integer":  # rule-based controllers, the base plan's greens
        x = rng.integers(lo, hi + 1).astype(float)
    elif kind == "half":
        x = rng.integers(lo, hi + 1) + 0.5
    elif kind == "third":
        x = rng.integers(lo, hi + 1) + 1.0 / 3.0
    elif kind == "equal_share":  # max-pressure with no pressure: the spare time split evenly
        x = lo + (total - lo.sum()) / n
    elif kind == "wide":
        x = rng.integers(-100, 300, n).astype(float)
    else:  # Webster: shares of the green time
        share = rng.uniform(0.01, 1.0, n)
        x = share / share.sum() * total
    return x, lo, hi, total


@pytest.mark.parametrize("kind", REQUEST_KINDS)
def test_whole_seconds_are_the_bisections_rounding(kind):
    """2000 requests of each kind: the same integers as before, to the last green."""
    rng = np.random.default_rng(REQUEST_KINDS.index(kind))
    for _ in range(2000):
        x, lo, hi, total = random_case(rng, kind)
        got = project_whole_seconds(x, lo, hi, total)
        want = rounded_before(x, lo, hi, total)
        assert got.dtype == want.dtype and got.shape == want.shape
        np.testing.assert_array_equal(got, want, err_msg=f"{x} in [{lo}, {hi}] sum {total}")


@PROPS
@given(st.data())
def test_whole_seconds_match_on_arbitrary_requests(data):
    """Hypothesis's requests (tiny, huge, negative, repeated values) give the same integers."""
    n = data.draw(st.integers(1, 8))
    lo = np.array(data.draw(st.lists(st.integers(1, 60), min_size=n, max_size=n)), float)
    hi = lo + np.array(data.draw(st.lists(st.integers(0, 200), min_size=n, max_size=n)), float)
    total = data.draw(st.integers(int(lo.sum()), int(hi.sum())))
    value = st.one_of(st.floats(-300, 300, allow_nan=False), st.integers(-300, 300),
                      st.floats(-1e12, 1e12, allow_nan=False))
    x = np.array(data.draw(st.lists(value, min_size=n, max_size=n)), float)
    np.testing.assert_array_equal(project_whole_seconds(x, lo, hi, total),
                                  rounded_before(x, lo, hi, total))


def count_bisections(monkeypatch) -> list[int]:
    """Count the calls of the module's bisection (the slow path)."""
    calls = [0]
    bisect = projection_module._bisect_capped_simplex

    def counting(*args):
        calls[0] += 1
        return bisect(*args)

    monkeypatch.setattr(projection_module, "_bisect_capped_simplex", counting)
    return calls


def test_policy_requests_take_the_exact_path(monkeypatch):
    """Float requests (what a policy sends) essentially never need the bisection."""
    calls = count_bisections(monkeypatch)
    rng = np.random.default_rng(7)
    for _ in range(2000):
        project_whole_seconds(*random_case(rng, "float32"))
    assert calls[0] <= 2, calls[0]


def test_tied_remainders_take_the_bisections_rounding(monkeypatch):
    """(30, 31, 32, 33) onto a sum of 124: tau = 0.5 ties four remainders, so the bisection's
    result decides which two greens get the second, as it always did."""
    calls = count_bisections(monkeypatch)
    x, lo, hi = np.array([30.0, 31.0, 32.0, 33.0]), np.full(4, 5.0), np.full(4, 60.0)
    got = project_whole_seconds(x, lo, hi, 124)
    assert calls[0] == 1
    np.testing.assert_array_equal(got, rounded_before(x, lo, hi, 124))
    assert got.sum() == 124


def test_feasible_integer_requests_are_returned_unchanged(monkeypatch):
    """A request that already is a feasible integer vector is the answer (exact path)."""
    calls = count_bisections(monkeypatch)
    lo, hi = np.array([10.0, 5.0, 5.0]), np.array([60.0, 40.0, 12.0])
    for x in ([10.0, 5.0, 12.0], [33.0, 17.0, 7.0], [60.0, 40.0, 5.0]):
        np.testing.assert_array_equal(project_whole_seconds(np.array(x), lo, hi, int(sum(x))), x)
    assert calls[0] == 0


def test_exact_projection_where_the_bisection_ran_out_of_halvings():
    """A spread of 1e300 needs about 1000 halvings to reach 1e-12; the bisection stopped after
    200 with a shift far from the solution. The exact shift solves it: the huge request takes its
    upper bound and the other two share the rest equally."""
    x = np.array([1e300, 0.0, 0.0])
    lo, hi = np.full(3, 1.0), np.full(3, 100.0)
    np.testing.assert_allclose(project_capped_simplex(x, lo, hi, 150.0), [100.0, 25.0, 25.0])


@pytest.mark.parametrize("total", [9.0, 40.5])
def test_whole_seconds_refuse_an_infeasible_total(total):
    """As the continuous projection: a total outside [sum lo, sum hi] is a PlanError."""
    with pytest.raises(PlanError, match="outside"):
        project_whole_seconds(np.array([1.0, 2.0]), np.full(2, 5.0), np.full(2, 20.0), total)
