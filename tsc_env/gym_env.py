"""A Gymnasium env for single-intersection scenarios: :class:`CycleSignalEnv` with its one agent.

================== ============================================================================
Import             ``gymnasium.make("tsc/Cologne1-v0")`` after ``import tsc_env``, or
                   ``SingleIntersectionEnv("ingolstadt1")``
Registered ids     ``tsc/Cologne1-v0``, ``tsc/Ingolstadt1-v0`` (RESCO maps; the ``resco`` extra),
                   ``tsc/SynthGrid1x1-v0`` (synthetic ``grid:1x1``)
Agents             exactly one: the scenario's only controlled intersection (its SUMO
                   traffic-light id, ``env.agent``); other scenarios are refused with a
                   ``ValueError`` pointing to their PettingZoo id
Action space       the agent's ``Box(min_green_s, max_green_s, shape=(n,), float32)``: the green
                   durations (seconds) of the next cycle, one per controllable green phase;
                   clipped and projected onto the cycle C, as in the PettingZoo env
Observation space  the agent's ``Box`` (default ``4 L + n + 1`` floats; see
                   :mod:`tsc_env.observations`)
Reward             ``-(waiting vehicle-seconds in the cycle) / ell(a)``, ``ell(a) = C / delta_s``;
                   ``reward="global"`` (default, the whole network) or ``"local"`` (the
                   intersection's incoming lanes); both are always in ``info``
Step               one signal cycle: C seconds of simulation
Episode end        ``truncated=True`` when the next cycle would end after the scenario's window;
                   ``terminated`` is always ``False`` (traffic has no terminal state)
================== ============================================================================

Every keyword argument of :class:`~tsc_env.env.CycleSignalEnv` passes through
(``gymnasium.make("tsc/SynthGrid1x1-v0", warmup_s=60, reward="local")``); ``scenario=`` may be
any scenario with one controlled intersection, e.g. ``"grid:1x1:duration=300"``.

``info`` is the agent's info dict of the PettingZoo env: ``greens`` (executed, seconds),
``cycle_s``, ``time_s``, ``reward_local``, ``reward_global``, ``trace`` with ``record_trace``, and
after the last step ``episode`` (the SUMO tripinfo metrics, :mod:`tsc_env.metrics`): this env
passes ``infos="full"`` by default (Gymnasium's clients take infos whose keys vary, and
``info["episode"]`` is their convention); ``infos="numeric"`` gives the PettingZoo env's fixed
numeric keys.

Seeding (Gymnasium's convention). ``reset(seed=s)`` runs SUMO with seed ``s`` (the same episode as
the PettingZoo env's ``reset(seed=s)``) and seeds :attr:`np_random`; a later ``reset()`` draws
the next SUMO seed from :attr:`np_random`, so a sequence of episodes is reproducible from the
first seed. Before any seeded reset, ``reset()`` uses the PettingZoo env's own sequence (its
``seed=`` constructor argument). The same seed and actions give identical results.

Rendering (docs/render.md): ``render_mode="rgb_array"`` or ``"human"`` (and ``render_every_s``,
``render_width_px``, ``render_color_by``) pass to the PettingZoo env; :meth:`render` returns its
frame of the current time ([H, W, 3] uint8; ``None`` in human mode, where sumo-gui shows the run),
and :attr:`frames` the last step's frames, one every ``render_every_s`` seconds of the cycle.
``gymnasium.wrappers.RecordVideo`` (moviepy) takes one frame per step, i.e. per cycle, at
``metadata["render_fps"]`` = 2 (a cycle every half second); for every frame of every cycle
record with ``tsc evaluate --video`` or :attr:`frames`.

Bad actions (wrong shape, NaN/inf, not numeric) are refused by the PettingZoo env with a
``ValueError`` naming the agent and the expected shape and range, before anything is simulated.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import pettingzoo

from tsc_env.env import CycleSignalEnv
from tsc_env.registration import static_agent_count
from tsc_env.scenarios import Scenario, get_scenario


def _refusal(scenario: Scenario, n_agents: int) -> ValueError:
    if scenario.env_id in pettingzoo.parallel_registry:
        use = f"pettingzoo.make('parallel', {scenario.env_id!r})"
    else:
        use = f"tsc_env.parallel_env({scenario.name!r})"
    return ValueError(
        f"scenario {scenario.name!r} has {n_agents} controlled intersections; the Gymnasium "
        f"env SingleIntersectionEnv needs exactly one. Use the multi-agent PettingZoo env "
        f"instead: {use}")


class SingleIntersectionEnv(gymnasium.Env):
    """Gymnasium env over a one-intersection :class:`CycleSignalEnv` (see module docstring).

    The wrapped PettingZoo env is :attr:`parallel_env`; its only agent is :attr:`agent`.
    """

    metadata = {"name": "tsc_single_intersection_v0", "render_modes": ["human", "rgb_array"],
                "render_fps": 2}
    """``render_fps``: what ``RecordVideo`` plays its one frame per step (cycle) at."""

    def __init__(self, scenario: str | Scenario, *, render_mode: str | None = None,
                 infos: str = "full", **kwargs: Any):
        sc = get_scenario(scenario)
        known = static_agent_count(sc)
        if known is not None and known != 1:  # refuse before building any network
            raise _refusal(sc, known)
        inner = CycleSignalEnv(sc, render_mode=render_mode, infos=infos, **kwargs)
        if len(inner.possible_agents) != 1:
            n = len(inner.possible_agents)
            inner.close()
            raise _refusal(sc, n)
        self.parallel_env = inner
        self.agent: str = inner.possible_agents[0]
        self.scenario = inner.scenario
        self.render_mode = inner.render_mode
        self.observation_space = inner.observation_space(self.agent)
        self.action_space = inner.action_space(self.agent)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode; returns ``(observation, info)`` (see module docstring for seeds)."""
        super().reset(seed=seed)
        sumo_seed = seed
        if seed is None and self._np_random is not None:
            sumo_seed = int(self._np_random.integers(0, 2**31 - 1))
        obs, infos = self.parallel_env.reset(seed=sumo_seed, options=options)
        return obs[self.agent], infos[self.agent]

    def step(self, action):
        """Run one cycle with these greens; ``(obs, reward, terminated, truncated, info)``."""
        obs, rewards, terms, truncs, infos = self.parallel_env.step({self.agent: action})
        a = self.agent
        return obs[a], float(rewards[a]), bool(terms[a]), bool(truncs[a]), infos[a]

    def render(self):
        """The PettingZoo env's :meth:`~tsc_env.env.CycleSignalEnv.render`: the frame of the
        current time (``"rgb_array"``, [H, W, 3] uint8), ``None`` in ``"human"`` mode."""
        return self.parallel_env.render()

    @property
    def frames(self):
        """The last ``reset``'s or step's frames (``"rgb_array"``; see :mod:`tsc_env.render`)."""
        return self.parallel_env.frames

    def close(self) -> None:
        """Close the PettingZoo env (and its SUMO run); safe to call more than once."""
        inner = getattr(self, "parallel_env", None)
        if inner is not None:
            inner.close()

    # -- read-only views of the PettingZoo env --------------------------------------------------
    @property
    def cycle_s(self) -> int:
        """The cycle C in seconds (one step)."""
        return self.parallel_env.cycle_s

    @property
    def n_cycles(self) -> int:
        """Steps per episode."""
        return self.parallel_env.n_cycles

    @property
    def seed_used(self) -> int | None:
        """The SUMO seed of the current episode."""
        return self.parallel_env.seed_used

    @property
    def episode_metrics(self):
        """Metrics of the finished episode (``None`` until the last step)."""
        return self.parallel_env.episode_metrics


__all__ = ["SingleIntersectionEnv"]
