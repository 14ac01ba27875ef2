"""The tables of a dataset: one recorded episode as two TensorDicts, and their integrity checks.

One transition = one signal cycle of the whole network. :func:`episode_to_tensordicts` turns an
episode's cycles (observations, the env's infos with traces) into the two tables below, padded to
a :class:`~tsc_algos.data.spec.DatasetSpec`'s sizes; :func:`check_tables` refuses tables whose
numbers cannot have come from an episode. The store (:mod:`tsc_algos.data.dataset`) writes and
reads these tables as memmap chunks; the transforms (:mod:`tsc_algos.data.transforms`) and the
trainers read the keys below.

**Transitions** (batch ``[T]``; ``"agents"`` has batch ``[T, N]``, agents in metadata order,
padded to the largest phase count ``P`` and observation size ``D``):

=================================== ========== ============================================
key                                 shape      meaning
=================================== ========== ============================================
("agents", "observation")           [T, N, D]  observation at the cycle's start (zero-padded)
("agents", "observation_mask")      [T, N, D]  True where the entry is real
("agents", "action")                [T, N, P]  executed greens, seconds
("agents", "base_action")           [T, N, P]  greens of the plan the action was drawn around
("agents", "phase_mask")            [T, N, P]  True for real greens
("agents", "switch_delay_s")        [T, N]     seconds from the cycle's start (the decision) to
                                               the start of the agent's greens: its own next
                                               cycle start (0 when cycles start together;
                                               with offsets, the tail of its running cycle
                                               comes first)
("next", "agents", "observation")   [T, N, D]  observation at the next cycle boundary
("next", "agents", "reward")        [T, N, 1]  local reward r_j of the cycle
("next", "reward")                  [T, 1]     global reward r_g
("next", "done"/"terminated"/       [T, 1]     episode end (truncation; never termination)
"truncated")
("cycle_s",)                        [T, 1]     cycle length C
("trace", "start"), ("trace",       [T]        the cycle's sampling steps in the steps table
"length")
("episode",), ("cycle_index",)      [T]        episode id (chunk) and cycle number in it
=================================== ========== ============================================

**Steps** (the cycle traces, batch ``[S]``, ragged via start/length because C varies between
plans): ("agents", "observation") [S, N, D], ("agents", "green") [S, N] (active green, -1 in a
transition), ("agents", "reward") [S, N] (-waiting of the sampling step, local),
("reward",) [S] (global), ("duration_s",) [S], ("time_s",) [S].
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import torch
from tensordict import TensorDict

from tsc_algos.data.spec import DatasetError, DatasetSpec


def _pad(rows: Sequence[np.ndarray], width: int, fill=0.0) -> np.ndarray:
    """Rows of different lengths as one float32 [len(rows), width] array, ``fill`` after each."""
    out = np.full((len(rows), width), fill, dtype=np.float32)
    for i, r in enumerate(rows):
        out[i, :len(r)] = r
    return out


def _mask(lengths: Sequence[int], width: int) -> np.ndarray:
    """[len(lengths), width] bool: True in row i for the first ``lengths[i]`` entries (real)."""
    return np.arange(width)[None, :] < np.asarray(lengths)[:, None]


def episode_to_tensordicts(spec: DatasetSpec, cycles: list[dict], base_greens: Mapping,
                           episode: int) -> tuple[TensorDict, TensorDict]:
    """Turn one recorded episode (per cycle: obs, infos with traces, next obs) into tables.

    ``cycles[t]`` has ``"obs"`` (dict agent -> array), ``"infos"`` (the env's infos of that step,
    with ``trace``), ``"next_obs"`` and ``"truncated"``.
    """
    A, P, D = spec.agents, spec.max_greens, spec.max_obs
    n_pg, n_obs = spec.n_greens, spec.obs_dims
    T = len(cycles)
    tr = {}
    tr["obs"] = np.stack([_pad([c["obs"][a] for a in A], D) for c in cycles])
    tr["next_obs"] = np.stack([_pad([c["next_obs"][a] for a in A], D) for c in cycles])
    tr["action"] = np.stack([_pad([c["infos"][a]["greens"] for a in A], P) for c in cycles])
    tr["base"] = np.broadcast_to(_pad([np.asarray(base_greens[a], float) for a in A], P),
                                 (T, len(A), P)).copy()
    r_loc = np.array([[c["infos"][a]["reward_local"] for a in A] for c in cycles], np.float32)
    r_glob = np.array([c["infos"][A[0]]["reward_global"] for c in cycles], np.float32)
    delay = np.array([[c["infos"][a]["switch_s"] - c["infos"][a]["time_s"] for a in A]
                      for c in cycles], np.int64)
    lengths = [len(c["infos"][A[0]]["trace"]["duration_s"]) for c in cycles]
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)
    # the steps table
    st_obs, st_green, st_rl = [], [], []
    for c in cycles:
        traces = [c["infos"][a]["trace"] for a in A]
        K = len(traces[0]["duration_s"])
        st_obs.append(np.stack([_pad(list(tr_["observation"]), D) for tr_ in traces], axis=1))
        st_green.append(np.stack([tr_["green"] for tr_ in traces], axis=1).reshape(K, len(A)))
        st_rl.append(np.stack([tr_["reward_local"] for tr_ in traces], axis=1))
    first = [c["infos"][A[0]]["trace"] for c in cycles]
    S = int(sum(lengths))
    trunc = torch.tensor([[bool(c["truncated"])] for c in cycles])
    transitions = TensorDict({
        "agents": TensorDict({
            "observation": torch.from_numpy(tr["obs"]),
            "observation_mask": torch.from_numpy(np.broadcast_to(
                _mask(n_obs, D), (T, len(A), D)).copy()),
            "action": torch.from_numpy(tr["action"]),
            "base_action": torch.from_numpy(tr["base"]),
            "phase_mask": torch.from_numpy(np.broadcast_to(_mask(n_pg, P), (T, len(A), P)).copy()),
            "switch_delay_s": torch.from_numpy(delay),
        }, batch_size=[T, len(A)]),
        "next": TensorDict({
            "agents": TensorDict({
                "observation": torch.from_numpy(tr["next_obs"]),
                "reward": torch.from_numpy(r_loc[..., None]),
            }, batch_size=[T, len(A)]),
            "reward": torch.from_numpy(r_glob[:, None]),
            "done": trunc.clone(), "truncated": trunc.clone(),
            "terminated": torch.zeros(T, 1, dtype=torch.bool),
        }, batch_size=[T]),
        "cycle_s": torch.tensor([[float(c["infos"][A[0]]["cycle_s"])] for c in cycles]),
        "trace": TensorDict({"start": torch.from_numpy(starts),
                             "length": torch.tensor(lengths, dtype=torch.int64)},
                            batch_size=[T]),
        "episode": torch.full((T,), int(episode), dtype=torch.int64),
        "cycle_index": torch.arange(T, dtype=torch.int64),
    }, batch_size=[T])
    steps = TensorDict({
        "agents": TensorDict({
            "observation": torch.from_numpy(np.concatenate(st_obs)),
            "green": torch.from_numpy(np.concatenate(st_green).astype(np.int64)),
            "reward": torch.from_numpy(np.concatenate(st_rl).astype(np.float32)),
        }, batch_size=[S, len(A)]),
        "reward": torch.from_numpy(np.concatenate([f["reward_global"] for f in first])
                                   .astype(np.float32)),
        "duration_s": torch.from_numpy(np.concatenate([f["duration_s"] for f in first])),
        "time_s": torch.from_numpy(np.concatenate([f["time_s"] for f in first])),
    }, batch_size=[S])
    return transitions, steps


def with_switch_delays(tr: TensorDict) -> TensorDict:
    """``tr`` with ``("agents", "switch_delay_s")`` = 0 where it lacks the field (tables recorded
    before it existed, all from plans whose cycles start together, where 0 is exact)."""
    if ("agents", "switch_delay_s") not in tr.keys(include_nested=True):
        tr = tr.clone()  # a loaded chunk is memory-mapped and locked
        tr["agents", "switch_delay_s"] = torch.zeros(tr["agents"].batch_size, dtype=torch.int64)
    return tr


def check_tables(spec: DatasetSpec, tr: TensorDict, st: TensorDict, where: str) -> None:
    """Refuse tables whose numbers cannot have come from an episode, naming the field:
    NaN/inf, masks that disagree with ``spec`` (``metadata.json``), executed greens that are not
    positive, cycle lengths that are not positive, trace indices outside the steps table.

    ``where`` names the tables in the :class:`DatasetError` (the store passes the chunk and the
    dataset root). The layout is this module's, so its checks live beside its writer.
    """
    try:
        for td in (tr, st):
            for key, value in td.items(include_nested=True, leaves_only=True):
                if value.is_floating_point() and not bool(torch.isfinite(value).all()):
                    raise DatasetError(f"{where}: field {key} holds NaN or inf")
        P, D = spec.max_greens, spec.max_obs
        pm = torch.from_numpy(_mask(spec.n_greens, P))
        om = torch.from_numpy(_mask(spec.obs_dims, D))
        if not bool((tr["agents", "phase_mask"] == pm).all()):
            raise DatasetError(f"{where}: field ('agents', 'phase_mask') disagrees with "
                               "metadata field 'n_greens'")
        if not bool((tr["agents", "observation_mask"] == om).all()):
            raise DatasetError(f"{where}: field ('agents', 'observation_mask') disagrees with "
                               "metadata field 'obs_dims'")
        for key in (("agents", "action"), ("agents", "base_action")):
            if not bool((tr[key][pm.expand_as(tr[key])] >= 1).all()):
                raise DatasetError(f"{where}: field {key} holds a green shorter than 1 s")
        if not bool((tr["cycle_s"] > 0).all()):
            raise DatasetError(f"{where}: field ('cycle_s',) holds a non-positive cycle")
        delay = tr["agents", "switch_delay_s"]
        if bool((delay < 0).any()):
            raise DatasetError(f"{where}: field ('agents', 'switch_delay_s') holds a negative "
                               "delay")
        start, length = tr["trace", "start"], tr["trace", "length"]
        expected = torch.cat([torch.zeros(1, dtype=length.dtype), length.cumsum(0)[:-1]])
        if bool((length < 1).any()) or not torch.equal(start, expected) or \
                int(length.sum()) != st.batch_size[0]:
            raise DatasetError(f"{where}: fields ('trace', 'start'/'length') do not index "
                               f"its {st.batch_size[0]} steps")
    except KeyError as err:
        raise DatasetError(f"{where} lacks field {err}") from None
