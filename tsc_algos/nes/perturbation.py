"""Perturbations of a fixed-time plan that keep the shared cycle and the green bounds.

theta = all greens of all intersections, concatenated (seconds). Every intersection k has its
greens' sum S_k = C - L_k; a perturbation must change all S_k by the same delta_C (the cycle
changes by delta_C everywhere) and keep every green within its bounds. Both samplers of the paper
(section "Evolution strategies for fixed-time traffic signal optimization") are implemented:

``least_phases``
    The anchor is the intersection with the fewest greens (the sum's variance n_i sigma^2 is
    smallest). Its deltas ~ N(0, sigma), clipped so its greens stay in range; delta_C is their sum.
    Every other intersection k draws n_k - 1 deltas ~ N(0, sigma); its last delta is delta_C minus
    their sum.
``conditioned``
    A random anchor with deltas ~ N(0, sigma / sqrt(n_i)); the others draw from
    N(0, sigma * other_scale(n_k)), ``other_scale`` defaulting to the paper's 1 / n_k (set
    ``other_scale="sqrt"`` for 1 / sqrt(n_k)).

*Repair* ("clipping the phase difference so that the new phases are valid"): delta_C is first
limited to the range every intersection can follow, then each intersection's perturbed greens are
projected (Euclidean, capped simplex) onto ``{sum = S_k + delta_C, min <= g <= max}``: the smallest
change that makes them valid, which leaves valid greens untouched.

*Antithetic mirrors*: the mirror of theta + eps is the feasible point reached by theta - eps after
the same repair. The paper's example: a 12-s green with eps = +4 gives 16 s, its mirror (8 s) is
clipped to the 10-s bound. The NES gradient uses the perturbations actually applied.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tsc_env.plan import SignalPlan, project_capped_simplex, round_preserving_sum

SAMPLERS = ("least_phases", "conditioned")


@dataclass(frozen=True)
class PlanGeometry:
    """The constraint structure of theta: greens per intersection, bounds, lost times."""

    n_greens: tuple[int, ...]
    lower: np.ndarray
    upper: np.ndarray
    lost_time_s: np.ndarray

    @classmethod
    def from_plan(cls, plan: SignalPlan) -> PlanGeometry:
        lo, hi = plan.bounds_vector()
        return cls(plan.n_greens, lo, hi, np.array([p.lost_time_s for p in plan], float))

    @property
    def slices(self) -> list[slice]:
        starts = np.cumsum([0, *self.n_greens])
        return [slice(int(a), int(a) + n) for a, n in zip(starts, self.n_greens)]

    def sums(self, theta: np.ndarray) -> np.ndarray:
        return np.array([theta[s].sum() for s in self.slices])

    def cycles(self, theta: np.ndarray) -> np.ndarray:
        return self.sums(theta) + self.lost_time_s

    def cycle_range(self) -> tuple[float, float]:
        """Shared cycle lengths every intersection can run (seconds)."""
        lo = max(self.lower[s].sum() + L for s, L in zip(self.slices, self.lost_time_s))
        hi = min(self.upper[s].sum() + L for s, L in zip(self.slices, self.lost_time_s))
        return float(lo), float(hi)

    def project(self, x: np.ndarray, cycle_s: float) -> np.ndarray:
        """Project every intersection of ``x`` onto the shared cycle ``cycle_s`` (real-valued)."""
        out = np.empty_like(x, dtype=float)
        for s, L in zip(self.slices, self.lost_time_s):
            out[s] = project_capped_simplex(x[s], self.lower[s], self.upper[s], cycle_s - L)
        return out

    def project_integer(self, x: np.ndarray, cycle_s: int) -> np.ndarray:
        """As :meth:`project`, then whole seconds keeping every sum (what SUMO runs)."""
        real = self.project(x, cycle_s)
        out = np.empty_like(real)
        for s in self.slices:
            out[s] = round_preserving_sum(real[s], self.lower[s], self.upper[s])
        return out

    def feasible_point(self, x: np.ndarray) -> np.ndarray:
        """The nearest shared-cycle point: the mean implied cycle, clipped to the shared range."""
        lo, hi = self.cycle_range()
        return self.project(x, float(np.clip(self.cycles(x).mean(), lo, hi)))


def apply_perturbation(geom: PlanGeometry, theta: np.ndarray, delta: np.ndarray,
                       delta_c: float) -> np.ndarray:
    """theta + delta repaired onto the common cycle change delta_c (limited to what all allow)."""
    lo, hi = geom.cycle_range()
    cycle = float(np.clip(geom.cycles(theta)[0] + delta_c, lo, hi))
    return geom.project(theta + delta, cycle)


@dataclass
class PerturbationSampler:
    """Draws constraint-keeping antithetic pairs around theta.

    Args:
        geometry: the plan's constraint structure.
        sigma: perturbation scale, seconds.
        kind: ``"least_phases"`` or ``"conditioned"``.
        other_scale: for ``conditioned``, the non-anchor scale: ``"n"`` (sigma / n_k, the paper's)
            or ``"sqrt"`` (sigma / sqrt(n_k)).
    """

    geometry: PlanGeometry
    sigma: float
    kind: str = "least_phases"
    other_scale: str = "n"

    def __post_init__(self) -> None:
        if self.kind not in SAMPLERS:
            raise ValueError(f"sampler kind={self.kind!r}; valid: {list(SAMPLERS)}")
        if self.other_scale not in ("n", "sqrt"):
            raise ValueError(f"other_scale={self.other_scale!r}; valid: 'n', 'sqrt'")
        if not self.sigma > 0:
            raise ValueError(f"sigma={self.sigma!r}; expected > 0 seconds")

    def raw(self, theta: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, float]:
        """One perturbation before repair: per-green deltas and the common cycle change."""
        g = self.geometry
        n = np.asarray(g.n_greens)
        if self.kind == "least_phases":
            anchor = int(np.argmin(n))
            anchor_scale, scales = self.sigma, np.full(len(n), self.sigma)
        else:
            anchor = int(rng.integers(len(n)))
            anchor_scale = self.sigma / np.sqrt(n[anchor])
            scales = self.sigma / (n if self.other_scale == "n" else np.sqrt(n))
        delta = np.zeros_like(theta, dtype=float)
        sl = g.slices
        a = sl[anchor]
        d_anchor = rng.normal(0.0, anchor_scale, n[anchor])
        d_anchor = np.clip(theta[a] + d_anchor, g.lower[a], g.upper[a]) - theta[a]
        delta[a] = d_anchor
        delta_c = float(d_anchor.sum())
        for k, s in enumerate(sl):
            if k == anchor:
                continue
            d = rng.normal(0.0, scales[k], n[k] - 1)
            delta[s] = np.append(d, delta_c - d.sum())
        return delta, delta_c

    def pair(self, theta: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """An antithetic pair of feasible real-valued plans (theta + eps, mirror)."""
        delta, delta_c = self.raw(theta, rng)
        return (apply_perturbation(self.geometry, theta, delta, delta_c),
                apply_perturbation(self.geometry, theta, -delta, -delta_c))

    def population(self, theta: np.ndarray, n_pairs: int,
                   rng: np.random.Generator) -> np.ndarray:
        """``2 * n_pairs`` feasible members [plus_0, minus_0, plus_1, minus_1, ...], real-valued."""
        members = []
        for _ in range(n_pairs):
            members.extend(self.pair(theta, rng))
        return np.stack(members)


def integer_members(geometry: PlanGeometry, members: Sequence[np.ndarray]) -> np.ndarray:
    """Round members to what SUMO runs: whole seconds, each on its own whole-second cycle."""
    out = []
    for x in members:
        cycle = round(float(geometry.cycles(np.asarray(x))[0]))
        out.append(geometry.project_integer(np.asarray(x), cycle))
    return np.stack(out)
