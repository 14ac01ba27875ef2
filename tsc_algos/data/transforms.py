"""The paper's data-side components: surrogate reward clipping, batch augmentation, truncated
value targets (sections "batch augmentation" and "surrogate reward clipping").

- :class:`SurrogateRewardClipping` is a TorchRL ``Transform`` for the replay buffer:
  ``r''_i = alpha * r_g + (1 - alpha) * min(r_i, c_i)``, with ``c_i`` a quantile (median or third
  quartile) of agent i's local rewards in the dataset.
- :class:`BatchAugmentation` (a replay transform whose inverse pass runs when data is written)
  expands stored transitions: from a cycle's trace, the
  cycle that starts at sampling step k while *every* intersection is still in its first green is a
  valid shorter transition: state = the trace's state at k, every first green shortened by
  k * delta_s (so the shared cycle becomes C - k delta_s for all), the same next state, and the
  rewards of the remaining sampling steps with the 1 / ell normalization recomputed,
  ``r' = -(sum_{m >= k} W_m) / ell'``, ``ell' = (C - k delta_s) / delta_s``.
- :func:`truncated_value_targets` builds, for every sampling step s of every cycle and every
  agent j, the phase code i of agent j at s and the target ``mean of the per-step rewards from s to
  the end of phase i`` (phase i = green i and the transition after it), the paper's Q-bar_i.
- :func:`phase_start_steps` gives, per cycle, agent and phase, the trace step where that phase
  starts: the paper's phase-start states ``s'_i`` at which the critic's target evaluates Q-bar_i;
  :class:`PhaseStartStates` is the replay transform that writes those steps with the data and
  gathers the states into each sampled batch.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs.transforms import Transform

QUANTILES = {"median": 0.5, "q3": 0.75, "third_quartile": 0.75}


# -- surrogate reward clipping --------------------------------------------------------------------

class SurrogateRewardClipping(Transform):
    """``r''_i = alpha r_g + (1 - alpha) min(r_i, c_i)`` written to ``out_key``.

    Args:
        clip: ``c_i`` per agent, shape [N] (see :meth:`fit`).
        alpha: weight of the global reward, in [0, 1]; alpha = 1 gives the global reward.
        local_key / global_key / out_key: where r_i [.., N, 1], r_g [.., 1] and r'' are.
    """

    def __init__(self, clip: torch.Tensor, alpha: float = 0.5,
                 local_key=("next", "agents", "reward"), global_key=("next", "reward"),
                 out_key=("next", "agents", "reward_src")):
        if not 0.0 <= alpha <= 1.0:
            raise ValueError(f"alpha={alpha!r}; expected 0 <= alpha <= 1")
        super().__init__(in_keys=[local_key, global_key], out_keys=[out_key])
        self.alpha = float(alpha)
        self.register_buffer("clip", torch.as_tensor(clip, dtype=torch.float32).reshape(-1))
        self.local_key, self.global_key, self.out_key = local_key, global_key, out_key

    @classmethod
    def fit(cls, local_rewards: torch.Tensor, quantile: str | float = "median",
            alpha: float = 0.5, where: torch.Tensor | None = None,
            **kwargs) -> SurrogateRewardClipping:
        """``c_i`` = the chosen quantile of agent i's local rewards ([T, N] or [T, N, 1]), over
        the rows where ``where`` ([T] bool) holds (all rows without it)."""
        q = QUANTILES.get(quantile, quantile) if isinstance(quantile, str) else float(quantile)
        if not isinstance(q, float) or not 0.0 <= q <= 1.0:
            raise ValueError(f"quantile={quantile!r}; valid: 'median', 'q3' or a number in [0, 1]")
        r = torch.as_tensor(local_rewards, dtype=torch.float32)
        r = r.reshape(r.shape[0], -1)
        if where is not None:
            r = r[torch.as_tensor(where, dtype=torch.bool).reshape(-1)]
            if r.shape[0] == 0:
                raise ValueError("SRC fit: no rows selected (where is all False)")
        return cls(torch.quantile(r, q, dim=0), alpha, **kwargs)

    def surrogate(self, r_local: torch.Tensor, r_global: torch.Tensor) -> torch.Tensor:
        clip = self.clip.to(r_local.device).reshape(*([1] * (r_local.ndim - 2)), -1, 1)
        glob = r_global.unsqueeze(-2) if r_global.ndim == r_local.ndim - 1 else r_global
        return self.alpha * glob + (1 - self.alpha) * torch.minimum(r_local, clip)

    def _call(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict.set(self.out_key, self.surrogate(tensordict.get(self.local_key),
                                                    tensordict.get(self.global_key)))
        return tensordict

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict)

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        return tensordict


# -- batch augmentation ---------------------------------------------------------------------------

class BatchAugmentation(Transform):
    """Expand transitions with the shorter cycles their traces contain (module docstring).

    A TorchRL ``Transform`` for the replay buffer, applied when data is *written*: its inverse
    pass, which ``ReplayBuffer.extend`` runs, returns the original transitions followed by the
    augmented ones (more rows than it got), with ``("augment_k",)`` = k (0 for originals);
    sampling leaves the stored rows as they are. ``steps`` is the dataset's steps table, where
    the cycles' traces are. ``factor`` = new size / old size of the last expansion.
    ``expand(transitions, steps)`` is the same expansion called directly.

    A shift k is kept only while every intersection is in its first green, every first green
    shortened together. Offsets: an intersection whose greens start ``("agents",
    "switch_delay_s")`` seconds after the cycle's start (its own next cycle start) runs the
    tail of its previous cycle first.
    A shift k is then valid for it while its greens have not started (``k delta_s`` at most its
    delay: its action is unchanged, the tail is not part of it) or while they have and it is
    still in their first green, which is shortened by the seconds it has run,
    ``k delta_s - delay``: the remaining schedule, exactly what the env runs from that state.
    With every delay 0 this is the rule above.
    """

    def __init__(self, delta_s: int, steps: TensorDictBase | None = None):
        super().__init__()
        self.delta_s = delta_s
        self.steps = steps
        self.factor = 1.0

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        if self.steps is None:
            raise ValueError("BatchAugmentation needs the dataset's steps table (steps=...) to "
                             "expand transitions when they are written")
        return self.expand(tensordict, self.steps)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return tensordict

    _call = forward

    @staticmethod
    def first_green_run(steps: TensorDictBase, per_agent: bool = False) -> np.ndarray:
        """``run[s]``: how many consecutive sampling steps from step ``s`` on have every agent
        in its first green (``[S + 1]``, 0 past the end); with ``per_agent`` each agent's own
        run (``[S + 1, N]``). The one condition both :meth:`count` and :meth:`expand` read."""
        first = (steps["agents", "green"] == 0).numpy()                 # [S, N] in green 0
        if not per_agent:
            first = first.all(-1, keepdims=True)
        run = np.zeros((first.shape[0] + 1, first.shape[1]), dtype=np.int64)
        for s in range(first.shape[0] - 1, -1, -1):
            run[s] = np.where(first[s], run[s + 1] + 1, 0)
        return run if per_agent else run[:, 0]

    @staticmethod
    def switch_delays(transitions: TensorDictBase) -> np.ndarray:
        """[T, N] seconds from each cycle's start to each agent's greens' start (0 for tables
        without the field: recorded from cycles that start together)."""
        key = ("agents", "switch_delay_s")
        if key in transitions.keys(include_nested=True):
            return transitions[key].reshape(transitions.batch_size[0], -1).numpy().astype(np.int64)
        return np.zeros(transitions["agents", "action"].shape[:2], np.int64)

    def _runs(self, transitions: TensorDictBase, steps: TensorDictBase) -> np.ndarray:
        """[T, N]: per agent, how many shifts k = 0, 1, ... from its cycle's start are valid in
        a row (class docstring), capped at the cycle's length: the same for all, every agent's
        shortest. Without offsets: its first-green run from the cycle's start.
        With a delay, the steps before its greens start are valid (its action is unchanged),
        then its first-green run from the first sampling step at or after their start."""
        start = transitions["trace", "start"].reshape(-1).numpy()
        length = transitions["trace", "length"].reshape(-1).numpy()
        delay = self.switch_delays(transitions)                            # [T, N]
        first = -(-delay // int(self.delta_s))                             # [T, N] step index
        table = self.first_green_run(steps, per_agent=True)                # [S + 1, N]
        rows = np.minimum(start[:, None] + first, table.shape[0] - 1)
        inside = first < length[:, None]
        run = first + np.where(inside, np.take_along_axis(table, rows, 0)
                               if rows.size else rows, 0)                  # [T, N]
        run = np.repeat(run.min(-1, keepdims=True), run.shape[1], axis=1)
        return np.minimum(run, length[:, None])

    def _shifts(self, transitions: TensorDictBase, steps: TensorDictBase) -> np.ndarray:
        """Per transition, how many shifts k = 1, 2, ... it has: those while steps start ..
        start + k are all in the first green of every agent, k < the cycle's length."""
        runs = self._runs(transitions, steps)
        return np.clip(runs.max(-1) - 1, 0, None) if runs.size else np.zeros(0, np.int64)

    def count(self, transitions: TensorDictBase, steps: TensorDictBase | None = None) -> int:
        """Rows :meth:`expand` returns for ``transitions`` (the originals and their shifts)."""
        steps = self.steps if steps is None else steps
        return int(transitions.batch_size[0] + self._shifts(transitions, steps).sum())

    def expand(self, transitions: TensorDictBase, steps: TensorDictBase) -> TensorDict:
        d = float(self.delta_s)
        T = transitions.batch_size[0]
        first = transitions.clone().set("augment_k", torch.zeros(T, dtype=torch.int64))
        runs = torch.as_tensor(self._runs(transitions, steps))             # [T, N]
        shifts = torch.as_tensor(self._shifts(transitions, steps))         # [T]
        M = int(shifts.sum())
        if M == 0:
            self.factor = 1.0
            return first
        # the rows in order: cycle by cycle, k = 1 .. shifts[t] within each
        t_idx = torch.repeat_interleave(torch.arange(T), shifts)
        k = torch.arange(M) - torch.repeat_interleave(shifts.cumsum(0) - shifts, shifts) + 1
        start = transitions["trace", "start"].reshape(-1).long()
        length = transitions["trace", "length"].reshape(-1).long()
        # each cycle's trace as [T, K(, N)], padded with zeros past its length; suffix sums
        # from step k on (per cycle, in double: the same sums the 1 / ell normalization needs)
        K = int(length.max())
        pos = torch.arange(K)
        inside = pos[None] < length[:, None]                                 # [T, K]
        rows_of = (start[:, None] + pos[None]).clamp_max(steps.batch_size[0] - 1)

        def suffix(x: torch.Tensor) -> torch.Tensor:
            x = x.double()[rows_of]
            x = torch.where(inside.reshape(*inside.shape, *([1] * (x.ndim - 2))), x, 0.0)
            return x.flip(1).cumsum(1).flip(1)

        rest = suffix(steps["duration_s"])[t_idx, k]                          # [M] seconds
        ell = rest / d
        r_glob = suffix(-steps["reward"])[t_idx, k]                          # waiting from k on
        r_loc = suffix(-steps["agents", "reward"])[t_idx, k]                 # [M, N]
        rows = transitions[t_idx].clone()
        s = start[t_idx] + k                                                 # steps row of k
        rows["agents", "observation"] = steps["agents", "observation"][s]
        valid = runs[t_idx] > k[:, None]                                     # first green to k
        act = rows["agents", "action"].clone()
        # the seconds each agent's greens have run by step k (0 before they start)
        ran_s = (k[:, None] * d - torch.as_tensor(self.switch_delays(transitions))[t_idx]
                 ).clamp_min(0)
        act[..., 0] = torch.where(valid, act[..., 0] - ran_s.to(act.dtype), act[..., 0])
        rows["agents", "action"] = act
        rows["next", "reward"] = (-(r_glob) / ell).float().reshape(M, 1)
        rows["next", "agents", "reward"] = (-(r_loc) / ell[:, None]).float()[..., None]
        rows["cycle_s"] = rest.float().reshape(M, 1)
        rows["trace", "start"] = s.to(transitions["trace", "start"].dtype).reshape(
            rows["trace", "start"].shape)
        rows["trace", "length"] = (length[t_idx] - k).to(
            transitions["trace", "length"].dtype).reshape(rows["trace", "length"].shape)
        rows["augment_k"] = k
        result = torch.cat([first, rows])
        self.factor = result.batch_size[0] / max(T, 1)
        return result


# -- truncated value targets ----------------------------------------------------------------------

def truncated_value_targets(transitions: TensorDictBase, steps: TensorDictBase,
                            n_greens: Sequence[int]) -> TensorDict:
    """Q-bar training pairs: one row per (cycle, sampling step), targets per agent.

    Keys: ``transition`` [M] (row of ``transitions``), ``step`` [M] (row of ``steps``: the state),
    ``("agents", "phase")`` [M, N] (phase code i of each agent at the step),
    ``("agents", "target_local")`` / ``("agents", "target_global")`` [M, N]: the mean per-step
    local / global reward from the step to the end of that agent's phase i.
    """
    starts = transitions["trace", "start"].numpy()
    lengths = transitions["trace", "length"].numpy()
    green_all = steps["agents", "green"].numpy()
    r_loc_all = steps["agents", "reward"].numpy().astype(np.float64)
    r_glob_all = steps["reward"].numpy().astype(np.float64)
    t_idx, s_idx, phases, tl, tg = [], [], [], [], []
    for t, (start, length) in enumerate(zip(starts.tolist(), lengths.tolist())):
        green = green_all[start:start + length].copy()              # [K, N]
        for k in range(1, length):  # a transition step belongs to the phase of the green before
            green[k] = np.where(green[k] < 0, green[k - 1], green[k])
        green[0] = np.where(green[0] < 0, 0, green[0])
        K, N = green.shape
        loc = np.empty((K, N))
        glob = np.empty((K, N))
        r_loc = r_loc_all[start:start + length]
        r_glob = r_glob_all[start:start + length]
        for j in range(N):
            # end of each step's phase segment, then means of suffixes within the segment
            change = np.flatnonzero(np.diff(green[:, j]) != 0) + 1
            bounds = np.append(change, K)
            end = bounds[np.searchsorted(bounds, np.arange(K), side="right")]
            c_loc = np.concatenate([[0.0], np.cumsum(r_loc[:, j])])
            c_glob = np.concatenate([[0.0], np.cumsum(r_glob)])
            n = end - np.arange(K)
            loc[:, j] = (c_loc[end] - c_loc[:K]) / n
            glob[:, j] = (c_glob[end] - c_glob[:K]) / n
        t_idx.append(np.full(K, t))
        s_idx.append(start + np.arange(K))
        phases.append(green)
        tl.append(loc)
        tg.append(glob)
    t_idx, s_idx = np.concatenate(t_idx), np.concatenate(s_idx)
    phases, tl, tg = np.concatenate(phases), np.concatenate(tl), np.concatenate(tg)
    M, N = len(t_idx), len(n_greens)
    return TensorDict({
        "transition": torch.as_tensor(t_idx, dtype=torch.int64),
        "step": torch.as_tensor(s_idx, dtype=torch.int64),
        "agents": TensorDict({"phase": torch.as_tensor(phases, dtype=torch.int64),
                              "target_local": torch.as_tensor(tl, dtype=torch.float32),
                              "target_global": torch.as_tensor(tg, dtype=torch.float32)},
                             batch_size=[M, N]),
    }, batch_size=[M])


def truncated_value_regression_targets(rows: TensorDictBase,
                                       src: SurrogateRewardClipping | None = None
                                       ) -> torch.Tensor:
    """Q-bar's regression target [M, N] from :func:`truncated_value_targets`' rows: agent j's
    global mean over its own phase segment, or with SRC agent j's own surrogate of its segment
    means, ``alpha * target_global[:, j] + (1 - alpha) * min(target_local[:, j], c_j)``."""
    glob = rows["agents", "target_global"]
    if src is None:
        return glob
    return src.surrogate(rows["agents", "target_local"][..., None], glob[..., None]).squeeze(-1)


def phase_start_steps(transitions: TensorDictBase, steps: TensorDictBase,
                      n_greens: Sequence[int]) -> torch.Tensor:
    """[T, N, P] rows of ``steps``: where phase p of agent j starts in cycle t's trace.

    The first sampling step whose phase code (as in :func:`truncated_value_targets`: a transition
    step belongs to the green before it) is p: the paper's ``s'_p``, at the sampling resolution.
    A phase with no step of its own (shorter than a sampling step, or cut off) takes the first
    step of a later phase, else the trace's last step; padded phases (p >= n_j) the first step.
    Phase 0 starts at the trace's first step (the transition's own state; with batch
    augmentation the shifted start k).
    """
    starts = transitions["trace", "start"].reshape(-1).long()
    lengths = transitions["trace", "length"].reshape(-1).long()
    green_all = steps["agents", "green"].long()
    T, N, P = starts.shape[0], len(n_greens), max(n_greens)
    out = torch.zeros(T, N, P, dtype=torch.int64)
    n = torch.as_tensor(list(n_greens))
    for lo in range(0, T, 2048):  # vectorized over blocks of cycles (bounded memory)
        s0, ln = starts[lo:lo + 2048], lengths[lo:lo + 2048]
        K = int(ln.max()) if ln.numel() else 0
        ar = torch.arange(K)
        valid = ar[None] < ln[:, None]                                      # [b, K]
        rows = (s0[:, None] + ar[None]).clamp_max(green_all.shape[0] - 1)
        green = green_all[rows]                                             # [b, K, N]
        green[:, 0] = green[:, 0].clamp_min(0)
        for k in range(1, K):  # a transition step belongs to the phase of the green before
            green[:, k] = torch.where(green[:, k] < 0, green[:, k - 1], green[:, k])
        last = (ln - 1).clamp_min(0)[:, None].expand(-1, N)                 # [b, N]
        for p in range(1, P):
            eq = (green == p) & valid[..., None]
            ge = (green >= p) & valid[..., None]
            k_eq, k_ge = eq.int().argmax(1), ge.int().argmax(1)             # first True
            k = torch.where(eq.any(1), k_eq, torch.where(ge.any(1), k_ge, last))
            out[lo:lo + 2048, :, p] = torch.where(p < n[None], s0[:, None] + k, s0[:, None])
        out[lo:lo + 2048, :, 0] = s0[:, None]
    return out


class PhaseStartStates(Transform):
    """The paper's phase-start states ``s'_p`` for the critic's target, as a replay transform.

    Written with the data (the inverse pass ``ReplayBuffer.extend`` runs, after batch
    augmentation when both are composed): ``step_key`` [T, N, P], the steps-table row where
    phase p of agent j starts in each cycle's trace (:func:`phase_start_steps`). Sampled
    (forward): ``out_key`` [B, N, P, N, D], the recorded joint observation at those rows, so a
    batch carries the states Q-bar is evaluated at.
    """

    def __init__(self, steps: TensorDictBase, n_greens: Sequence[int],
                 step_key=("agents", "phase_start_step"),
                 out_key=("agents", "phase_start_observation")):
        super().__init__()
        self.steps, self.n_greens = steps, list(n_greens)
        self.step_obs = steps["agents", "observation"]
        self.step_key, self.out_key = step_key, out_key

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict.set(self.step_key, phase_start_steps(tensordict, self.steps, self.n_greens))
        return tensordict

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict.set(self.out_key, self.step_obs[tensordict.get(self.step_key)])
        return tensordict

    _call = forward
