"""Projection math of a plan: the capped simplex of one intersection's greens for a cycle.

Arrays in, arrays out, no plan objects: :meth:`~tsc_env.plan.IntersectionProgram.project` calls
:func:`project_whole_seconds` with its bounds, and NES's perturbation repair uses these directly.
The shift of the projection is exact (:func:`_shift`, no iteration), computed in plain Python
floats: one intersection has a handful of greens, and numpy's per-call cost would dominate.
"""

from __future__ import annotations

import bisect
import math
import sys

import numpy as np

from tsc_env.plan.errors import PlanError

FLOOR_SLACK_S = 1e-9
"""What :func:`round_preserving_sum` adds before taking the floor: a value a hair below a whole
second (float noise of the projection) counts as that second."""


def project_capped_simplex(x: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                           total: float) -> np.ndarray:
    """Euclidean projection of ``x`` onto ``{sum y = total, lo <= y <= hi}``, exact.

    The solution is ``clip(x - tau, lo, hi)`` for a shift ``tau`` that meets the sum, found
    without iterating (:func:`_shift`). The problem is invariant to shifting ``x`` by a constant,
    so ``x`` is first centred on its median entry: requests like ``[2e15] * n`` then lose no
    precision to the subtraction of ``tau``. A ``total`` outside ``[sum lo, sum hi]`` (beyond
    1e-9) is a :class:`PlanError`.
    """
    _check_total(lo, hi, total)
    x = _centred(x)
    if not x.size:
        return x
    return np.clip(x - _shift(x.tolist(), lo.tolist(), hi.tolist(), float(total)), lo, hi)


def project_whole_seconds(x: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                          total: int) -> np.ndarray:
    """Closest integer vector to ``x`` in ``{sum g = total, lo <= g <= hi}`` (integer bounds):
    :func:`round_preserving_sum` of the projection, exactly as plans have always been rounded.

    Plans were rounded from the bisection's projection (:func:`_bisect_capped_simplex`), which is
    within float noise (:func:`_noise_bound`) of the exact one. That noise only matters where a
    rounding decision is that close: a value at the edge of a whole second, or remainders tied at
    the cut of the largest-remainder step (integer and half-second requests do it: ``(30, 31, 32,
    33)`` onto a sum of 124 needs ``tau = 0.5`` and ties four remainders, and the bisection's last
    bits chose which two get the second). Such requests are rounded from the bisection's result,
    every other one from the exact projection; either way every executed green is what it was
    before the exact projection.
    """
    _check_total(lo, hi, total)
    values = np.asarray(x, dtype=float).reshape(-1).tolist()
    if values and all(map(math.isfinite, values)):
        low, high = lo.tolist(), hi.tolist()
        xc = _centred_values(values)
        tau = _shift(xc, low, high, float(total))
        y = [min(max(v - tau, a), b) for v, a, b in zip(xc, low, high)]
        greens = _robust_rounding(y, low, high, int(total), _noise_bound(xc, high, total))
        if greens is not None:
            return np.array(greens, dtype=float)
    return round_preserving_sum(_bisect_capped_simplex(x, lo, hi, float(total)), lo, hi, total)


def round_preserving_sum(y: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                         total: int | None = None) -> np.ndarray:
    """Round to integers keeping the integer sum (``total``, default ``round(sum(y))``) and the
    integer bounds: largest remainder. Whatever float noise ``y`` carries, the result sums to
    ``total`` exactly when ``sum(lo) <= total <= sum(hi)``."""
    target = round(float(y.sum())) if total is None else int(total)
    base = np.clip(np.floor(y + FLOOR_SLACK_S), lo, hi)
    short = target - int(base.sum())
    order = np.argsort(-(y - base), kind="stable")
    while short > 0 and np.any(base < hi):  # one unit per green and pass, largest remainder
        for i in order:
            if short <= 0:
                break
            if base[i] < hi[i]:
                base[i] += 1
                short -= 1
    while short < 0 and np.any(base > lo):  # float noise that pushed the floor above the target
        for i in order[::-1]:
            if short >= 0:
                break
            if base[i] > lo[i]:
                base[i] -= 1
                short += 1
    return base


# -- internals ---------------------------------------------------------------------------------
def _check_total(lo: np.ndarray, hi: np.ndarray, total: float) -> None:
    """Refuse a total the bounds cannot reach (1e-9 of slack for float sums)."""
    if not lo.sum() - 1e-9 <= total <= hi.sum() + 1e-9:
        raise PlanError(f"sum {total} outside [{lo.sum()}, {hi.sum()}]")


def _centred(x: np.ndarray) -> np.ndarray:
    """``x`` (as floats) minus its median entry, kept within +-1e300 (no overflow to inf)."""
    x = np.asarray(x, dtype=float)
    if x.size:
        with np.errstate(over="ignore", invalid="ignore"):
            x = np.clip(x - np.sort(x)[x.size // 2], -1e300, 1e300)
    return x


def _centred_values(x: list[float]) -> list[float]:
    """:func:`_centred` for a non-empty list of finite floats, in plain Python."""
    median = sorted(x)[len(x) // 2]
    return [min(max(v - median, -1e300), 1e300) for v in x]


def _shift(x: list[float], lo: list[float], hi: list[float], total: float) -> float:
    """The ``tau`` with ``sum clip(x - tau, lo, hi) = total`` (non-empty ``x``), in closed form.

    The sum is continuous, non-increasing and linear between its breakpoints ``x - hi`` (an entry
    leaves its upper bound) and ``x - lo`` (it reaches its lower bound). A binary search over the
    sorted breakpoints finds the piece where it crosses ``total``; there the entries free of their
    bounds are known, and ``sum(free x) - m tau + sum(bounds of the others) = total`` gives
    ``tau`` with one division. A total at or beyond a bound sum (within the caller's slack) puts
    every entry on that bound.
    """
    breaks = sorted([v - b for v, b in zip(x, hi)] + [v - a for v, a in zip(x, lo)])

    def minus_sum(tau: float) -> float:  # increasing in tau, for bisect's ascending order
        return -sum(min(max(v - tau, a), b) for v, a, b in zip(x, lo, hi))

    k = bisect.bisect_right(breaks, -total, key=minus_sum) - 1  # last breakpoint: sum >= total
    if k < 0:
        return breaks[0]
    if k == len(breaks) - 1:
        return breaks[-1]
    inside = 0.5 * (breaks[k] + breaks[k + 1])
    free_x, fixed, m = 0.0, 0.0, 0
    for v, a, b in zip(x, lo, hi):
        if v - b >= inside:
            fixed += b
        elif v - a <= inside:
            fixed += a
        else:
            free_x += v
            m += 1
    if m == 0:  # adjacent floats: the piece has no interior
        return breaks[k]
    return (free_x + fixed - total) / m


def _noise_bound(x: list[float], hi: list[float], total: float) -> float:
    """An entry-wise bound on how far the bisection's projection of the centred request ``x``
    and the exact one can be apart (seconds).

    The bisection stops within 1e-12 s of where its computed sum crosses the total; that sum
    and the exact shift are each off by a few units in the last place of their ``n`` terms,
    none larger than ``scale``. The bound takes 16 times both (measured on 60000 random requests,
    integer, fractional and float32, bounds up to a day: the largest difference was 3% of it).
    """
    scale = 2.0 * max(map(abs, x)) + abs(float(total)) + max(map(abs, hi))
    return 16.0 * (1e-12 + len(x) * sys.float_info.epsilon * scale)


def _robust_rounding(y: list[float], lo: list[float], hi: list[float], total: int,
                     noise: float) -> list[float] | None:
    """What :func:`round_preserving_sum` gives for ``y``, if it gives the same for every vector
    within ``noise`` of ``y`` entry by entry; else ``None``.

    It does when no ``y + FLOOR_SLACK_S`` is within ``noise`` of a whole second (every floor is
    certain), the missing seconds go out in one pass (one each to the greens below their upper
    bound) and the remainders that get a second are more than ``2 noise`` above those that do
    not; then which ones get it does not depend on the order of equal remainders either.
    """
    base = []
    for v, a, b in zip(y, lo, hi):
        shifted = v + FLOOR_SLACK_S
        if abs(shifted - round(shifted)) <= noise:
            return None
        base.append(float(min(max(math.floor(shifted), a), b)))
    short = total - int(sum(base))
    below = [i for i, (g, b) in enumerate(zip(base, hi)) if g < b]
    if not 0 <= short <= len(below):
        return None
    by_remainder = sorted(below, key=lambda i: y[i] - base[i], reverse=True)
    if 0 < short < len(below):
        gap = (y[by_remainder[short - 1]] - base[by_remainder[short - 1]]
               - (y[by_remainder[short]] - base[by_remainder[short]]))
        if not gap > 2.0 * noise:
            return None
    for i in by_remainder[:short]:
        base[i] += 1.0
    return base


def _bisect_capped_simplex(x: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                           total: float) -> np.ndarray:
    """The projection by bisection on ``tau`` (200 halvings at most, to 1e-12), as plans were
    projected before :func:`_shift`: :func:`project_whole_seconds` rounds from it where the
    rounding depends on its last bits, so that those requests keep their integers."""
    _check_total(lo, hi, total)
    x = _centred(x)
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
