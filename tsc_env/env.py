"""The cycle-based traffic-signal environment: one PettingZoo step per signal cycle.

================== ============================================================================
Import             ``from tsc_env import parallel_env, env`` or
                   ``pettingzoo.make("parallel", "tsc/Arterial5-v0")`` after ``import tsc_env``
Actions            Continuous
Parallel API       Yes (every agent acts at the same cycle boundary)
Agents             one per signalized intersection (its SUMO traffic-light id);
                   arterial5: ``J1`` .. ``J5``
Action space       ``Box(min_green_s, max_green_s, shape=(n_j,), float32)``: the green durations
                   (seconds) of the agent's next cycle, one per controllable green phase
Observation space  ``Box`` (see :mod:`tsc_env.observations`; default ``4 L_j + n_j + 1``),
                   plus one trailing element, the missing flag (1.0 = the agent's camera is
                   down, 0.0 = valid; bounds [0, 1]), only with a fault model (``faults=...``)
                   or ``missing_flag=True``; without them, shapes are unchanged
Rewards            ``-(waiting vehicle-seconds in the cycle) / ell(a)``, ``ell(a) = C / delta_s``;
                   ``reward="global"`` (network, default), ``"local"`` (own incoming lanes) or a
                   callable; both are always in ``infos[agent]``
Episode            the scenario's window [begin, end] after a warm-up under the base plan;
                   truncated when the next cycle would end after ``end``; never terminated
================== ============================================================================

Step semantics (docs/env.md, "Offsets and cycle modes"). The env decides at fixed boundaries
t, every decision interval T seconds (``cycle="shared"``: T = C, one step is one cycle). At each
boundary every agent gives the greens of its next own cycle. The env checks every action (shape,
finiteness, the agent set) before touching the simulation; then clips each to its bounds and, in
shared mode, projects it onto the shared cycle C (the Euclidean projection onto
``{sum g = C - L_j, min <= g <= max}``, rounded to whole seconds keeping the sum; in own mode it
is only rounded). Intersection j switches to it at its next own cycle start at or after t (the
base plan's cycle starts are ``begin + offset_s + k C_j``), finishing its running cycle until
then; an action that has not started by the next boundary is replaced by the newer one. The env
simulates T seconds and returns. With every offset 0 and one shared cycle every intersection
switches at t, exactly as a plain cycle-per-step env. Out-of-range but finite values are
therefore clipped (and projected), not errors; what ran is ``infos[agent]["greens"]``.

Arguments of :class:`CycleSignalEnv`:

================= ===========================================================================
``scenario``      a :class:`~tsc_env.scenarios.Scenario` or its name (``"arterial5"``)
``plan``          the base plan (warm-up, first ``last_greens``, the cycle C); default: the
                  scenario's current plan. A :class:`~tsc_env.plan.SignalPlan` or a JSON path
``cycle``         ``"auto"`` (default): ``"own"`` when the base plan's cycles differ and no
                  ``cycle_s`` is given, else ``"shared"``; ``"shared"``: all intersections run one
                  cycle C (the paper's constraint); ``"own"``: each its own cycle (greens + L_j)
``cycle_s``       shared mode's C in seconds; default the base plan's (if the base plan's cycles
                  differ, its longest cycle clipped to what every intersection can run)
``decision_s``    own mode's decision interval T (default: the base plan's longest cycle);
                  shared mode: T = C
``delta_s``       sampling step in seconds (default 5)
``reward``        ``"global"``, ``"local"`` or ``f(agent, r_local, r_global, info)``
``observation``   ``"default"``, ``"queue"``, ``"pressure"``, an ObservationFunction or
                  ``f(reading, spec)``; the resolved function is ``env.observation_fn``
``record_trace``  put the cycle's per-sampling-step data in ``infos[agent]["trace"]``
``infos``         ``"auto"`` (default): ``"full"`` with ``record_trace``, else ``"numeric"``;
                  ``"numeric"``: only the fixed numeric keys below, the same at reset and every
                  step (what TorchRL's ``PettingZooWrapper`` and other spec-building clients
                  need); ``"full"``: also ``trace`` (with ``record_trace``) and, after the last
                  step, ``episode``. In every mode the metrics are ``env.episode_metrics`` and
                  the last step's traces ``env.last_traces``
``junction_waiting`` count vehicles halted inside junctions (internal lanes) in the global
                  reward too (exact network-wide waiting; reads 3x the edges every second)
``warmup_s``      override the scenario's warm-up (seconds)
``seed``          seeds the sequence of SUMO seeds used by ``reset()`` without a seed
``faults``        camera outages (:mod:`tsc_env.faults`): ``None`` (default), a
                  :class:`~tsc_env.faults.FaultModel` or a spec string (``"outage:0.2"``,
                  ``"schedule:J1@1800-2400"``); seeded from the reset seed on its own stream,
                  so the traffic's randomness is unchanged
``fault_fill``    what a missing observation holds instead of the camera's lane readings
                  (queue, vehicles, speed, waiting, outgoing vehicles): ``"zeros"`` (default) or
                  ``"last"`` (the agent's last valid reading at a cycle boundary; zeros if it
                  has none yet in the episode). The agent's own last greens and the time
                  fraction are not camera data and stay current. Rewards are never affected
``missing_flag``  append the missing flag to every observation (default: only with ``faults``)
``emissions``     SUMO's emissions device on every vehicle (default ``True``): the episode's
                  CO2 / fuel / NOx metrics. ``False`` leaves them NaN and runs SUMO about 20%
                  faster with the same traffic (the device only records); the stages that only
                  read waiting (NES queries, exploration, checkpoint evaluation) turn it off
``backend``       ``"auto"`` (default): ``"process"``, libsumo in a process of its own for each
                  episode (:mod:`tsc_env.sim_process`): every episode gives what plain ``sumo``
                  gives, whatever the process ran before, and any number of live envs per
                  process; ``"libsumo"`` (in this process: one live env per process, and on a
                  few maps an episode can depend on the process's history) or ``"traci"``
``render_mode``   ``None`` (default: nothing drawn, nothing more read from SUMO);
                  ``"rgb_array"``: frames drawn headless (:mod:`tsc_env.render`) every
                  ``render_every_s`` seconds, ``render()`` returns the frame of the current
                  time and ``env.frames`` the last step's; ``"human"``: sumo-gui on
                  ``$DISPLAY``, through traci (refused at construction without a display)
``render_every_s`` seconds between frames (default 5): frames at ``first_decision_s + k *
                  render_every_s``; ``render_width_px`` (default 1280) and
                  ``render_color_by`` (``"speed"``, default, or ``"waiting"``) shape them
================= ===========================================================================

``observation``, ``faults``, ``fault_fill`` and ``missing_flag`` make up ``env.sensors`` (a
:class:`~tsc_env.sensors.Sensors`); ``env.faults``, ``env.fault_fill`` and ``env.missing_flag``
read them back.

``infos[agent]`` after every step (``infos="numeric"``, the default without traces: exactly
these keys, at reset too): ``greens`` (this step's action as executed, seconds),
``cycle_s`` (shared: C; own: the cycle of those greens), ``time_s`` (the boundary t the step
started at), ``switch_s`` (the second the greens start: the intersection's next cycle start at or
after t; ``< t + T`` when they started within the step, always so in shared mode),
``reward_local``, ``reward_global``; in ``infos="full"`` (the default with ``record_trace``)
with ``record_trace`` also ``trace``, and after the last step also ``episode``
(:mod:`tsc_env.metrics`, from SUMO's tripinfo). ``reset`` gives the
same numeric keys (the base plan's greens, zero rewards, ``switch_s`` the first cycle start at
or after ``begin``). With a fault model or ``missing_flag``
also ``observation_missing`` (bool: the observation returned with this info is an outage's
fill), at reset and every step, and the trace gets ``observation_missing`` per sampling step;
trace observations during an outage are filled like the cycle's observations.

Outage timing: random outages are drawn per cycle (decision ``k``: the observation at reset is
``k = 0``, the one after step ``k`` is ``k``); a cycle's random state also covers the trace
samples taken during it. Scheduled windows are checked at each observation's simulation time.

Rendering (docs/render.md). With ``render_mode="rgb_array"`` the env draws a frame at every
second ``first_decision_s + k * render_every_s`` it simulates (the warm-up has none): after SUMO
simulated up to that second, before any program installed at it, so the heads show SUMO's
reported state (that of the second just simulated). ``reset`` draws the frame of the first
decision; a step draws those in ``(t, t + T]`` (the last step's run to ``end`` included).
``env.frames`` / ``env.frame_times_s`` are the last ``reset``'s or step's, ``render()`` the frame
of the env's current time (drawn then if the grid misses it), and ``env.on_frame``, when set,
is called ``on_frame(time_s, frame)`` with every frame as it is drawn (a video writer). Frames
only read SUMO: every number the env returns is the same, bit for bit, with or without them.

Who does what: the env runs SUMO and measures the truth, each agent's
:class:`~tsc_env.observations.Reading` (its lanes, its last greens, the time fraction); it asks
``env.sensors`` for the agent's observation from it (``observe``: missing or not, the fill, the
remembered last valid reading, the missing flag) and for the observation spaces (``space``).
The rewards are computed here from the same run and never pass through the sensors.
"""

from __future__ import annotations

import bisect
import contextlib
import dataclasses
import os
import shutil
import tempfile
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from tsc_env.faults import FaultModel, resolve_faults
from tsc_env.metrics import EpisodeMetrics, episode_metrics
from tsc_env.network import green_movements, lane_edge, network_edges, read_layouts
from tsc_env.observations import (
    AgentSpec,
    LaneLayout,
    ObservationFunction,
    ReadingBatch,
    make_observation,
)
from tsc_env.plan import IntersectionProgram, PlanError, SignalPlan
from tsc_env.render import (
    DEFAULT_RENDER_EVERY_S,
    DEFAULT_WIDTH_PX,
    GuiSimulationConfig,
    NetRenderer,
    check_color_by,
    check_display,
    check_render_every_s,
    check_render_mode,
    check_width_px,
    net_renderer,
    read_frame_state,
    signal_status,
)
from tsc_env.rewards import RewardFn, co2_cycle_reward, cycle_reward, needs_co2, resolve_reward
from tsc_env.scenarios import Scenario, get_scenario
from tsc_env.sensors import FAULT_FILLS as FAULT_FILLS  # also importable from here
from tsc_env.sensors import Sensors, check_fill, check_missing_flag
from tsc_env.sim_process import ProcessSimulation, start_simulation
from tsc_env.simulation import (
    EDGE_CO2,
    LANE_QUEUE,
    BackendFallbackWarning,
    Simulation,
    SimulationConfig,
    SumoError,
    check_backend,
    resolve_backend,
)

INFOS_MODES = ("auto", "numeric", "full")
"""``infos=``: ``"numeric"`` (fixed numeric keys, the same at reset and every step), ``"full"``
(also ``trace`` and, after the last step, ``episode``), ``"auto"`` (the default: ``"full"`` with
``record_trace``, else ``"numeric"``)."""

CYCLE_MODES = ("auto", "shared", "own")
"""``cycle=``: ``"shared"`` (one cycle C, the paper), ``"own"`` (each intersection its own cycle),
``"auto"`` (the default: own when the base plan's cycles differ and no ``cycle_s`` is given)."""


def default_shared_cycle(plan: SignalPlan) -> int:
    """The documented rule for C: the plan's shared cycle, or else its longest cycle clipped to
    the range every intersection can run."""
    if plan.shared_cycle_s is not None:
        return plan.shared_cycle_s
    lo, hi = plan.shared_cycle_range_s
    if lo > hi:
        raise PlanError(f"no cycle length fits every intersection: their green bounds allow "
                        f"{ {p.tls_id: p.cycle_range_s for p in plan} }")
    return int(np.clip(max(plan.cycles_s.values()), lo, hi))


_LIVE_WORKDIRS: set[str] = set()
"""The work folders of this process's open envs (made when built or reset, removed at close)."""


def remove_work_folders() -> None:
    """Remove every open env's work folder: for a process about to end without closing its
    envs (a pool worker whose parent is gone, :func:`tsc_env.util.exit_with_parent`)."""
    while _LIVE_WORKDIRS:
        shutil.rmtree(_LIVE_WORKDIRS.pop(), ignore_errors=True)


class CycleSignalEnv(ParallelEnv):
    """PettingZoo parallel env over SUMO; one step is one signal cycle (see module docstring).

    What an agent observes, and what it sees while its camera is down, is asked of one object,
    :attr:`sensors` (:class:`~tsc_env.sensors.Sensors`); the env measures the truth and runs SUMO.
    """

    metadata = {"name": "tsc_cycle_signal_v0", "render_modes": ["human", "rgb_array"],
                "render_fps": 10, "is_parallelizable": True}
    """``render_fps``: a video of the default 5-s frames at 10 frames a second plays 50x the
    simulation's speed (a 150-s cycle in 3 s)."""

    def __init__(
        self,
        scenario: str | Scenario = "arterial5",
        *,
        plan: SignalPlan | str | os.PathLike | None = None,
        cycle: str = "auto",
        cycle_s: int | None = None,
        decision_s: int | None = None,
        delta_s: int = 5,
        reward: str | RewardFn = "global",
        observation: str | ObservationFunction | Callable = "default",
        record_trace: bool = False,
        junction_waiting: bool = False,
        infos: str = "auto",
        warmup_s: int | None = None,
        seed: int | None = None,
        backend: str = "auto",
        emissions: bool = True,
        faults: FaultModel | str | None = None,
        fault_fill: str = "zeros",
        missing_flag: bool | None = None,
        render_mode: str | None = None,
        render_every_s: int = DEFAULT_RENDER_EVERY_S,
        render_width_px: int = DEFAULT_WIDTH_PX,
        render_color_by: str = "speed",
    ):
        # Each step refuses its own bad arguments, in this order (cheap checks before any file).
        fault_model = self._check_arguments(faults, fault_fill, missing_flag, cycle, cycle_s,
                                            delta_s, infos, backend)
        self._check_render(render_mode, render_every_s, render_width_px, render_color_by,
                           backend)
        self._resolve_plan(scenario, plan, cycle, cycle_s, decision_s)
        self._resolve_timing(delta_s, warmup_s)
        self._resolve_outputs(reward, observation, fault_model, fault_fill, missing_flag,
                              record_trace, infos)
        if not isinstance(emissions, bool):
            raise ValueError(f"emissions={emissions!r}; expected True (SUMO's emissions device on "
                             "every vehicle: the emission metrics) or False (NaN emission "
                             "metrics, ~20% faster SUMO runs, the same traffic)")
        self.backend = "traci" if render_mode == "human" else backend
        self.emissions = emissions
        self.render_mode = render_mode
        self.render_every_s = int(render_every_s)
        self.render_width_px = int(render_width_px)
        self.render_color_by = render_color_by
        self.render_title = self.scenario.name
        """Written in each frame's header (``rgb_array``); a video recorder names the
        controller here."""
        self.on_frame: Callable[[int, np.ndarray], None] | None = None
        """Called ``on_frame(time_s, frame)`` with every frame as it is drawn (``rgb_array``)."""
        self._build_agent_specs()
        self._build_spaces()
        self._index_lanes()
        self._index_edges(junction_waiting)
        self._init_episode_state(seed)

    # -- construction steps (called once, in this order, by __init__) -------------------------
    @staticmethod
    def _check_arguments(faults: FaultModel | str | None,
                         fault_fill: str, missing_flag: bool | None, cycle: str,
                         cycle_s: int | None, delta_s: int, infos: str,
                         backend: str) -> FaultModel | None:
        """Refuse bad plain arguments before any file is read; return the fault model (a spec
        string is parsed here, so a malformed one is refused this early too)."""
        fault_model = resolve_faults(faults)
        check_fill(fault_fill)
        check_missing_flag(missing_flag)
        if cycle not in CYCLE_MODES:
            raise ValueError(f"cycle={cycle!r}; valid: 'shared' (every intersection one cycle), "
                             "'own' (each intersection its own cycle), 'auto' (own when the "
                             "base plan's cycles differ, else shared)")
        if cycle_s is not None and not _whole_seconds(cycle_s):
            raise ValueError(f"cycle_s={cycle_s!r}; expected a whole number of seconds >= 1 "
                             "(SUMO runs 1-s steps), within the range every intersection can "
                             "run, or None for the base plan's cycle")
        if not (isinstance(delta_s, (int, np.integer)) and delta_s >= 1):
            raise ValueError(f"delta_s={delta_s!r}; expected a whole number of seconds >= 1")
        if not isinstance(infos, str) or infos not in INFOS_MODES:
            raise ValueError(f"infos={infos!r}; valid: 'auto' ('full' with record_trace, else "
                             "'numeric'), 'numeric' (fixed numeric keys at reset and every "
                             "step), 'full' (also 'trace' and, after the last step, 'episode')")
        check_backend(backend)
        return fault_model

    @staticmethod
    def _check_render(render_mode: object, render_every_s: object, render_width_px: object,
                      render_color_by: object, backend: str) -> None:
        """Refuse bad render arguments, and human mode without a display (or with libsumo,
        which has no GUI), before any file is read."""
        check_render_mode(render_mode)
        check_render_every_s(render_every_s)
        check_width_px(render_width_px)
        check_color_by(render_color_by)
        if render_mode == "human":
            if backend == "libsumo":
                raise ValueError("backend='libsumo' with render_mode='human': sumo-gui runs "
                                 "through traci (libsumo has no GUI); valid: backend='auto' or "
                                 "'traci'")
            check_display()

    def _resolve_plan(self, scenario: str | Scenario, plan: SignalPlan | str | os.PathLike | None,
                      cycle: str, cycle_s: int | None, decision_s: int | None) -> None:
        """The scenario, its files, the cycle mode and the base plan (shared mode: projected
        onto the shared cycle C; own mode: as given), the decision interval T; a plan for
        other intersections or other signal programs is refused (:class:`PlanError`)."""
        self.scenario = get_scenario(scenario)
        self.files = self.scenario.files()
        if plan is None:
            plan = self.scenario.current_plan()
        elif not isinstance(plan, SignalPlan):
            plan = SignalPlan.load(plan)
        expected = self.scenario.current_plan()
        if set(plan.tls_ids) != set(expected.tls_ids):
            raise PlanError(f"plan intersections {sorted(plan.tls_ids)} do not match scenario "
                            f"{self.scenario.name!r}: {sorted(expected.tls_ids)}")
        plan.check_compatible(expected)  # same signal programs (states, transitions)
        if cycle == "auto":
            cycle = "shared" if cycle_s is not None or plan.shared_cycle_s is not None else "own"
        self.cycle_mode = cycle
        if cycle == "own":
            if cycle_s is not None:
                raise ValueError(f"cycle_s={cycle_s!r} is the shared cycle of cycle='shared'; in "
                                 "cycle='own' each intersection runs its own cycle (set the "
                                 "decision interval with decision_s)")
            self.cycle_s = None
            self.base_plan = plan
            if decision_s is None:
                decision_s = max(plan.cycles_s.values())
            if not (isinstance(decision_s, (int, np.integer)) and not isinstance(decision_s, bool)
                    and decision_s >= 1):
                raise ValueError(f"decision_s={decision_s!r}; expected a whole number of "
                                 "seconds >= 1")
            self.decision_s = int(decision_s)
            return
        self.cycle_s = int(cycle_s) if cycle_s is not None else default_shared_cycle(plan)
        self.base_plan = plan.project(self.cycle_s)  # raises PlanError if C is infeasible
        if decision_s is not None and decision_s != self.cycle_s:
            raise ValueError(f"decision_s={decision_s!r}; in cycle='shared' the decision "
                             f"interval is the shared cycle ({self.cycle_s} s)")
        self.decision_s = self.cycle_s

    def _resolve_timing(self, delta_s: int, warmup_s: int | None) -> None:
        """The sampling step and the warm-up (seconds); a cycle must fit the episode window."""
        self.delta_s = int(delta_s)
        self.warmup_s = self.scenario.warmup_s if warmup_s is None else int(warmup_s)
        if not 0 <= self.warmup_s <= self.scenario.begin_s:
            raise ValueError(f"warmup_s={self.warmup_s}; expected 0 <= warmup_s <= begin "
                             f"({self.scenario.begin_s} s)")
        window = self.scenario.end_s - self.first_decision_s
        if self.decision_s > window:
            what = "cycle_s" if self.cycle_mode == "shared" else "decision_s"
            raise ValueError(f"{what}={self.decision_s} is longer than the episode window "
                             f"({window} s)")

    def _resolve_outputs(self, reward: str | RewardFn,
                         observation: str | ObservationFunction | Callable,
                         fault_model: FaultModel | None, fault_fill: str,
                         missing_flag: bool | None, record_trace: bool, infos: str) -> None:
        """What a step returns: the reward function, the sensors (observation function, faults,
        fill, missing flag), whether traces are recorded and which infos."""
        self.reward_mode = reward
        self._reward_fn = resolve_reward(reward)
        self.reads_co2 = needs_co2(reward)  # CO2 rewards: the edges' CO2 read every second
        self.sensors = Sensors(make_observation(observation), fault_model, fill=fault_fill,
                               missing_flag=missing_flag)
        self.record_trace = bool(record_trace)
        if infos == "auto":
            infos = "full" if self.record_trace else "numeric"
        self.infos_mode = infos

    def _build_agent_specs(self) -> None:
        """The agents (the base plan's intersections) and each one's static facts, read from the
        net: incoming/outgoing lanes, speed limits, green bounds, movements per green."""
        self.possible_agents = list(self.base_plan.tls_ids)
        self.sensors.validate(self.possible_agents)
        self.agents: list[str] = []
        layouts = read_layouts(self.files.net_file, self.possible_agents)
        self.specs: dict[str, AgentSpec] = {}
        for prog in self.base_plan:
            lay = layouts[prog.tls_id]
            self.specs[prog.tls_id] = AgentSpec(
                prog.tls_id, lay.incoming_lanes,
                np.array([lay.lane_speed_mps[ln] for ln in lay.incoming_lanes], np.float32),
                prog.n_greens, np.asarray(prog.min_green_s, np.float32),
                np.asarray(prog.max_green_s, np.float32), lay.outgoing_lanes,
                green_movements(prog, lay))

    def _build_spaces(self) -> None:
        """Observation spaces (from the sensors) and action spaces (green bounds, seconds)."""
        self.observation_spaces = {a: self.sensors.space(s) for a, s in self.specs.items()}
        self.action_spaces = {
            a: spaces.Box(s.min_green_s, s.max_green_s, dtype=np.float32)
            for a, s in self.specs.items()}

    def _index_lanes(self) -> None:
        """The observed lanes of all agents concatenated (one SUMO read for all), with each
        agent's slice (:class:`~tsc_env.observations.LaneLayout`): incoming lanes, and outgoing
        lanes for the functions that need them."""
        self._lanes = [ln for a in self.possible_agents for ln in self.specs[a].incoming_lanes]
        self._out_lanes = [ln for a in self.possible_agents for ln in self.specs[a].outgoing_lanes]
        self._layout = LaneLayout.of({a: self.specs[a] for a in self.possible_agents})

    def _index_edges(self, junction_waiting: bool) -> None:
        """The edges read every second for the rewards: global = every road edge (plus
        junction-internal edges with ``junction_waiting``), local = an agent's incoming edges
        (positions in the global list)."""
        self.junction_waiting = bool(junction_waiting)
        self._edges = network_edges(self.files.net_file, internal=self.junction_waiting)
        position = {e: i for i, e in enumerate(self._edges)}
        self._agent_edges = {
            a: np.array(sorted({position[lane_edge(ln)] for ln in self.specs[a].incoming_lanes}))
            for a in self.possible_agents}

    def _init_episode_state(self, seed: int | None) -> None:
        """No episode yet (``step`` before ``reset`` is refused); the work folder with the base
        plan's additional file; the generator of the SUMO seeds of ``reset()`` without a seed."""
        self._seed_rng = np.random.default_rng(seed)
        self._sim: Simulation | ProcessSimulation | None = None
        self._workdir: Path | None = None  # made at reset, removed at close
        self._ensure_workdir()
        self._time = self.scenario.begin_s
        self._done = True
        self.seed_used: int | None = None
        self._cycle_index = 0
        self._metrics: EpisodeMetrics | None = None
        self._last_traces: dict[str, dict[str, np.ndarray]] | None = None
        self.backend_used: str | None = None  # the current (or last) run's backend
        self._warned_fallback = False
        self._renderer: NetRenderer | None = None  # rgb_array: made at the first reset
        self._frames: list[np.ndarray] = []
        self._frame_times: list[int] = []
        self._current_frame: tuple[int, np.ndarray] | None = None

    # -- PettingZoo API ----------------------------------------------------------------------
    # plain lookups: a functools.cache on a method would hold every env alive (measured by
    # benchmarks/soak.py: one leaked env and work folder per episode)
    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    def _ensure_workdir(self) -> None:
        """The env's folder for SUMO's outputs and the base plan's additional file."""
        if self._workdir is not None and self._workdir.is_dir():
            return
        self._workdir = Path(tempfile.mkdtemp(prefix="tsc-env-"))
        _LIVE_WORKDIRS.add(str(self._workdir))
        self._base_add = self.base_plan.write_sumo_additional(
            self._workdir / "base_plan.add.xml", program_id="tsc-base",
            align_to_s=self.scenario.begin_s)

    def sumo_config(self, seed: int) -> SimulationConfig:
        """The SUMO run an episode with this seed uses; plain ``sumo`` with it is the reference
        (``render_mode="human"``: the same run in sumo-gui)."""
        sc = self.scenario
        cfg = SimulationConfig(
            net_file=self.files.net_file, route_files=self.files.route_files,
            additional_files=(*self.files.additional_files, str(self._base_add)),
            begin_s=sc.begin_s - self.warmup_s, end_s=sc.end_s, seed=int(seed),
            tripinfo_file=str(self._workdir / "tripinfo.xml"),
            statistics_file=str(self._workdir / "statistics.xml"),
            time_to_teleport_s=sc.time_to_teleport_s, extra_args=sc.sumo_args,
            backend=self.backend, emissions=self.emissions)
        return GuiSimulationConfig.of(cfg) if self.render_mode == "human" else cfg

    def _start_config(self, seed: int) -> SimulationConfig:
        """:meth:`sumo_config` with the backend this run uses (``"auto"`` resolved now: traci
        when a libsumo run is open in the process, said once per env with a warning)."""
        cfg = self.sumo_config(seed)
        backend = resolve_backend(self.backend)
        if self.backend == "auto" and backend == "traci" and not self._warned_fallback:
            self._warned_fallback = True
            warnings.warn("backend='auto': another env's libsumo simulation is live in this "
                          "process (libsumo runs one per process), so this env runs SUMO "
                          "through traci (the same numbers, slower per call); pass "
                          "backend='traci' to silence this, or use one process per env",
                          BackendFallbackWarning, stacklevel=3)
        return dataclasses.replace(cfg, backend=backend)

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start a fresh SUMO run (seeded), simulate the warm-up, observe at ``begin``."""
        self._close_sim()
        if seed is None:
            seed = int(self._seed_rng.integers(0, 2**31 - 1))
        elif not isinstance(seed, (int, np.integer)) or isinstance(seed, bool):
            raise ValueError(f"seed={seed!r}; expected an integer")
        self.seed_used = int(seed)
        self.sensors.reset(self.possible_agents, self.seed_used, self.n_cycles)
        self._cycle_index = 0
        self._ensure_workdir()
        self._sim = start_simulation(self._start_config(self.seed_used))
        self.backend_used = self._sim.backend
        sim = self._sim
        sim.watch_edges(self._edges, (LANE_QUEUE, EDGE_CO2) if self.reads_co2 else
                            (LANE_QUEUE,))
        sim.step(self.first_decision_s)
        self._time = sim.time_s
        self._frames, self._frame_times, self._current_frame = [], [], None
        self._last_greens = {p.tls_id: np.asarray(p.greens_s, np.float32) for p in self.base_plan}
        self._last_cycle = {p.tls_id: float(p.cycle_s) for p in self.base_plan}
        # each intersection's running program and one of its cycle starts (the base plan runs
        # from the additional file with its offsets), and the program waiting for its next
        # cycle start (with that start), if any
        begin = self.scenario.begin_s
        self._running = {p.tls_id: (begin + p.offset_s, p) for p in self.base_plan}
        self._pending: dict[str, tuple[int, IntersectionProgram]] = {}
        self._metrics = None
        self._last_traces = None
        self.agents = list(self.possible_agents)
        self._done = False
        if self.render_mode == "rgb_array":
            self._capture(self._time)
        observed = self._observe_all(self._read_lanes())
        obs = {a: o for a, (o, _) in observed.items()}
        infos = {a: {"greens": self._last_greens[a].copy(), "cycle_s": self._info_cycle(a),
                     "time_s": self._time, "switch_s": self._next_cycle_start(a, self._time),
                     "reward_local": 0.0, "reward_global": 0.0,
                     **({"reward_co2_local": 0.0, "reward_co2_global": 0.0}
                        if self.reads_co2 else {})}
                 for a in self.agents}
        if self.missing_flag:
            for a in self.agents:
                infos[a]["observation_missing"] = observed[a][1]
        return obs, infos

    def step(self, actions: Mapping[str, Any]):
        """Run one cycle with every agent's greens; see the module docstring.

        A SUMO failure during the cycle (:class:`~tsc_env.simulation.SumoError`) ends the
        episode: the run is closed and the error raised; ``reset`` starts a clean one."""
        try:
            return self._step(actions)
        except SumoError:
            self._close_sim()
            self._done = True
            self.agents = []
            raise

    def _step(self, actions: Mapping[str, Any]):
        if self.seed_used is None:
            raise RuntimeError("step() called before reset(); call reset() first")
        if self._done or self._sim is None:
            raise RuntimeError("the episode is over (truncated or closed); call reset() to start "
                               "a new one")
        programs = self._validate(actions)
        sim, t0, C, d = self._sim, self._time, self.decision_s, self.delta_s
        self._frames, self._frame_times = [], []
        # every action waits for its intersection's next cycle start (a newer one replaces it)
        for a, prog in programs.items():
            self._pending[a] = (self._next_cycle_start(a, t0), prog)
        segments = {a: [self._running[a]] for a in self.agents}  # what ran when, for traces
        self._switch_due(t0, segments)

        n_steps = -(-C // d)
        edges = self._edges
        wait = np.zeros((n_steps, len(edges)), np.float64)  # halted vehicle-seconds per edge
        co2 = np.zeros_like(wait) if self.reads_co2 else None  # mg per edge
        trace_obs: dict[str, list[np.ndarray]] = {a: [] for a in self.agents}
        trace_down: dict[str, list[bool]] = {a: [] for a in self.agents}
        for k in range(n_steps):
            if self.record_trace:
                sampled = self._observe_all(self._read_lanes(), cycle_time_s=k * d,
                                            remember=False)
                for a, (o, down) in sampled.items():
                    trace_obs[a].append(o)
                    trace_down[a].append(down)
            self._run_to(t0 + min(C, (k + 1) * d), segments, wait[k],
                         None if co2 is None else co2[k])
        self._time = sim.time_s
        self._cycle_index += 1

        for a, prog in programs.items():
            self._last_greens[a] = np.asarray(prog.greens_s, np.float32)
            self._last_cycle[a] = float(prog.cycle_s)
        switch_s = {a: (self._pending[a][0] if a in self._pending else segments[a][-1][0])
                    for a in self.agents}
        per_agent = {a: wait[:, idx].sum(axis=1) for a, idx in self._agent_edges.items()}
        global_wait = wait.sum(axis=1)
        r_global = cycle_reward(global_wait.sum(), C, d)
        truncated = self._time + C > self.scenario.end_s
        if truncated:
            self._finish_episode()
        elif self.render_mode == "rgb_array":
            self._capture_current()

        lanes = self._read_lanes() if not truncated else self._final_lanes
        obs, rewards, infos = {}, {}, {}
        traces = {}
        for a in self.agents:
            r_local = cycle_reward(per_agent[a].sum(), C, d)
            info = {"greens": np.asarray(programs[a].greens_s, np.float32),
                    "cycle_s": self._info_cycle(a, programs[a]), "time_s": t0,
                    "switch_s": switch_s[a], "reward_local": r_local, "reward_global": r_global}
            if co2 is not None:
                info["reward_co2_local"] = co2_cycle_reward(
                    co2[:, self._agent_edges[a]].sum(), C, d)
                info["reward_co2_global"] = co2_cycle_reward(co2.sum(), C, d)
            if self.record_trace:
                traces[a] = self._trace(a, segments[a], trace_obs[a], per_agent[a],
                                        global_wait, t0)
                if self.missing_flag:
                    traces[a]["observation_missing"] = np.array(trace_down[a], bool)
                if self.infos_mode == "full":
                    info["trace"] = traces[a]
            if truncated and self.infos_mode == "full":
                info["episode"] = self._metrics.to_dict()
            rewards[a] = float(self._reward_fn(a, r_local, r_global, info))
            infos[a] = info
        for a, (o, down) in self._observe_all(lanes).items():  # every agent at once
            obs[a] = o
            if self.missing_flag:
                infos[a]["observation_missing"] = down
        self._last_traces = traces if self.record_trace else None
        terminations = dict.fromkeys(self.agents, False)
        truncations = dict.fromkeys(self.agents, truncated)
        if truncated:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def render(self) -> np.ndarray | None:
        """``render_mode="rgb_array"``: the frame of the env's current time (after ``reset``:
        the first decision; after a step: its end, or ``end`` after the last), [H, W, 3]
        uint8; the step's frames are :attr:`frames`. ``"human"``: ``None`` (sumo-gui shows the
        run live). ``None`` mode: ``None``, with a warning (PettingZoo's convention)."""
        if self.render_mode is None:
            warnings.warn("render() called with render_mode=None; pass render_mode='rgb_array' "
                          "or 'human' to the constructor", UserWarning, stacklevel=2)
            return None
        if self.render_mode == "human":
            return None
        if self._current_frame is None:
            raise RuntimeError("render() called before reset(); call reset() first")
        return self._current_frame[1]

    @property
    def frames(self) -> list[np.ndarray]:
        """The frames of the last ``reset`` (one, at the first decision) or step (every
        ``render_every_s`` grid second in ``(t, t + T]``; the last step's run to ``end``
        included), oldest first; ``[]`` unless ``render_mode="rgb_array"``."""
        return list(self._frames)

    @property
    def frame_times_s(self) -> list[int]:
        """The simulation second of each of :attr:`frames`."""
        return list(self._frame_times)

    @property
    def simulation(self) -> Simulation | ProcessSimulation | None:
        """The live SUMO run (``None`` between episodes), for tools that read SUMO directly
        (or, in human mode, drive sumo-gui's view: ``env.simulation.conn.gui``); anything that
        changes SUMO's state through it voids the env's guarantees."""
        return self._sim

    @property
    def renderer(self) -> NetRenderer | None:
        """The frames' :class:`~tsc_env.render.NetRenderer` (its ``view`` is the world -> pixel
        transform); made at the first ``reset`` with ``render_mode="rgb_array"``."""
        return self._renderer

    def close(self) -> None:
        """End the SUMO run and remove the env's work folder (a later ``reset`` makes a new one)."""
        self._close_sim()
        self._frames, self._frame_times = [], []
        self._done = True
        self.agents = []
        if self._workdir is not None:
            shutil.rmtree(self._workdir, ignore_errors=True)
            _LIVE_WORKDIRS.discard(str(self._workdir))
            self._workdir = None

    def __del__(self):
        with contextlib.suppress(Exception):  # interpreter shutdown: modules may be gone
            self.close()

    def __getstate__(self) -> dict:
        """A copy (pickle, ``copy.deepcopy``; SuperSuit's ``concat_vec_envs_v1`` copies the env
        it is given) is the same env with no episode: no SUMO run and its own work folder, made
        at its first ``reset``; the original is untouched."""
        state = self.__dict__.copy()
        state.update(_sim=None, _workdir=None, _done=True, agents=[], seed_used=None,
                     _metrics=None, _last_traces=None, backend_used=None,
                     _warned_fallback=False, _renderer=None, _frames=[], _frame_times=[],
                     _current_frame=None, on_frame=None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)

    # -- properties a user may read ------------------------------------------------------------
    @property
    def time_s(self) -> int:
        """Simulation time of the current cycle boundary (seconds)."""
        return self._time

    @property
    def episode_metrics(self) -> EpisodeMetrics | None:
        """Metrics of the finished episode (``None`` until the last step); in every ``infos``
        mode (``infos="full"`` also puts ``.to_dict()`` in the last step's infos)."""
        return self._metrics

    @property
    def last_traces(self) -> dict[str, dict[str, np.ndarray]] | None:
        """The last step's traces, agent -> trace (see docs/env.md, "Traces"), with
        ``record_trace=True`` in every ``infos`` mode; ``None`` without traces or before the
        first step of an episode."""
        return self._last_traces

    @property
    def observation_fn(self) -> ObservationFunction:
        """The resolved observation function (the ``observation`` argument), e.g. its ``name``."""
        return self.sensors.observation_fn

    @property
    def faults(self) -> FaultModel | None:
        """The camera fault model (``faults`` argument, resolved); ``None``: cameras never fail."""
        return self.sensors.faults

    @property
    def fault_fill(self) -> str:
        """What a missing observation's camera data holds: ``"zeros"`` or ``"last"``."""
        return self.sensors.fill

    @property
    def missing_flag(self) -> bool:
        """Whether observations end with the missing flag (and infos carry
        ``observation_missing``)."""
        return self.sensors.missing_flag

    @property
    def first_decision_s(self) -> int:
        """Simulation time of the first decision (the observation of ``reset``): ``begin`` plus
        the base plan's smallest offset, so that an action is taken where the intersections'
        cycles start, not up to a cycle before (the grids' default plans all start their cycle
        60 s after their 300-s begin). With every offset 0, ``begin``. The seconds before it run
        the base plan and count in the episode's metrics, not in any step's reward."""
        return self.scenario.begin_s + min(p.offset_s for p in self.base_plan)

    @property
    def decision_times_s(self) -> list[int]:
        """Simulation times of the episode's decisions (``reset``'s observation and each step's
        start): ``first_decision_s + m T`` for ``m < n_cycles``."""
        return [self.first_decision_s + m * self.decision_s for m in range(self.n_cycles)]

    @property
    def n_cycles(self) -> int:
        """Steps per episode: whole decision intervals (shared mode: cycles) from the first
        decision to the window's end."""
        return (self.scenario.end_s - self.first_decision_s) // self.decision_s

    # -- internals -----------------------------------------------------------------------------
    def _info_cycle(self, agent: str, program: IntersectionProgram | None = None) -> int:
        """``infos[agent]["cycle_s"]``: shared mode C; own mode the cycle of the agent's greens
        (``program``, default the base plan's)."""
        if self.cycle_mode == "shared":
            return self.cycle_s
        return int((program or self.base_plan[agent]).cycle_s)

    def _next_cycle_start(self, agent: str, t: int) -> int:
        """The first cycle start of the agent's running program at or after time ``t``."""
        start, prog = self._running[agent]
        return int(t + (start - t) % prog.cycle_s)

    def _switch_due(self, now: int, segments: dict[str, list]) -> None:
        """Install the pending programs whose cycle start is ``now`` (before SUMO simulates
        second ``now``); the intersection then runs them from green 1."""
        for a in [a for a, (s, _) in self._pending.items() if s == now]:
            _, prog = self._pending.pop(a)
            self._sim.install_cycle(prog)
            self._running[a] = (now, prog)
            if a in segments:
                segments[a].append((now, prog))

    def _run_to(self, until: int, segments: dict[str, list], out: np.ndarray | None,
                co2_out: np.ndarray | None = None) -> None:
        """Simulate to ``until``, switching each intersection to its pending program at its
        cycle start on the way; with ``out``, add each second's halted vehicles per edge."""
        sim = self._sim
        now = sim.time_s
        rendering = self.render_mode == "rgb_array"
        while now < until:
            self._switch_due(now, segments)
            nxt = min([s for s, _ in self._pending.values() if now < s < until] + [until])
            if rendering:  # stop at each frame second too (the same seconds, simulated alike)
                nxt = min(nxt, self._next_frame_s(now))
            if out is None:
                sim.step(nxt)
            elif co2_out is not None:
                sim.accumulate_edges(nxt - now, self._edges, {LANE_QUEUE: out, EDGE_CO2: co2_out})
            else:
                sim.accumulate_edge_halting(nxt - now, self._edges, out)
            now = nxt
            if rendering and (now - self.first_decision_s) % self.render_every_s == 0:
                self._capture(now)

    def _validate(self, actions: Mapping[str, Any]) -> dict[str, IntersectionProgram]:
        """Check every action first, then build the projected programs; nothing is applied."""
        if not isinstance(actions, Mapping):
            raise ValueError("actions must be a dict agent -> greens, got "
                             f"{type(actions).__name__}")
        missing = [a for a in self.agents if a not in actions]
        unknown = [a for a in actions if a not in self.agents]
        if missing or unknown:
            raise ValueError(f"actions must have exactly one entry per agent {self.agents}; "
                             f"missing {missing}, unknown {unknown}")
        greens = {}
        for a in self.agents:
            spec = self.specs[a]
            valid = (f"expected shape ({spec.n_greens},) green durations in seconds, within "
                     f"[{spec.min_green_s.tolist()}, {spec.max_green_s.tolist()}]")
            try:
                raw = np.asarray(actions[a])
                if raw.dtype.kind not in "iuf":  # bools, complex, strings, objects, dates
                    raise TypeError
                x = raw.astype(np.float64)
            except (TypeError, ValueError, OverflowError):
                raise ValueError(f"agent {a!r}: action {actions[a]!r} is not numeric (a real "
                                 f"number array); {valid}") from None
            if x.shape != (spec.n_greens,):
                raise ValueError(f"agent {a!r}: action has shape {x.shape}; {valid}")
            if not np.all(np.isfinite(x)):
                raise ValueError(f"agent {a!r}: action {x.tolist()} has NaN or inf; {valid}")
            greens[a] = x
        return {a: self.base_plan[a].with_greens(self.base_plan[a].project(
            np.clip(x, self.specs[a].min_green_s, self.specs[a].max_green_s), self.cycle_s))
            for a, x in greens.items()}

    def _read_lanes(self) -> dict[str, np.ndarray]:
        """The observed lanes' queue, vehicles, mean speed and waiting, read now."""
        arr = self._sim.read_lanes(self._lanes)
        out = {"queue": arr[:, 0], "vehicles": arr[:, 1], "speed": arr[:, 2], "waiting": arr[:, 3]}
        if self.observation_fn.needs_outgoing:
            out["out_vehicles"] = self._sim.read_lanes(self._out_lanes)[:, 1]
        return out

    def _readings(self, lanes: Mapping[str, np.ndarray], time_s: int) -> ReadingBatch:
        """Every agent's true reading at ``time_s``: its slice of ``lanes``, its last greens and
        cycle, the time fraction of the episode."""
        sc = self.scenario
        fraction = min(max((time_s - sc.begin_s) / (sc.end_s - sc.begin_s), 0.0), 1.0)
        return ReadingBatch(lanes, self._layout, self._last_greens, self._last_cycle,
                            float(fraction))

    def _observe_all(self, lanes: Mapping[str, np.ndarray], *, cycle_time_s: int = 0,
                     remember: bool = True) -> dict[str, tuple[np.ndarray, bool]]:
        """Each agent's observation at ``time_s + cycle_time_s`` and whether it is missing, from
        the sensors, in agent order. ``remember``: cycle boundaries only, so the ``last`` fill
        (and hence every observation) never depends on ``record_trace``."""
        t = self._time + cycle_time_s
        return self.sensors.observe_batch(self._readings(lanes, t), self.agents,
                                          self._cycle_index, t, remember=remember)

    def _trace(self, agent: str, segments: list[tuple[int, IntersectionProgram]],
               obs: list[np.ndarray], local: np.ndarray, glob: np.ndarray,
               t0: int) -> dict[str, np.ndarray]:
        """Per-sampling-step record of one decision interval (for batch augmentation /
        truncated values). ``segments``: (cycle start, program) of the program running at
        ``t0`` and of each one started in the interval; the phase at a sampling instant is the
        one of the program in force then, at its position in its cycle."""
        C, d = self.decision_s, self.delta_s
        starts = np.arange(0, C, d)
        durations = np.minimum(d, C - starts)
        green_of_phase = {k: i for i, k in enumerate(segments[0][1].green_indices)}
        phase_idx = [_phase_at(segments, t0 + s) for s in range(0, C, d)]
        return {
            "time_s": (t0 + starts).astype(np.int64),
            "duration_s": durations.astype(np.int64),
            "observation": np.stack(obs).astype(np.float32),
            "phase_index": np.array(phase_idx, np.int64),
            "green": np.array([green_of_phase.get(k, -1) for k in phase_idx], np.int64),
            "reward_local": (-local).astype(np.float32),
            "reward_global": (-glob).astype(np.float32),
        }

    def _next_frame_s(self, now: int) -> int:
        """The first frame second after ``now``: ``first_decision_s + k render_every_s``."""
        r = self.render_every_s
        return now + r - (now - self.first_decision_s) % r

    def _draw(self, time_s: int) -> np.ndarray:
        """The frame of ``time_s`` (now); it becomes what :meth:`render` returns."""
        if self._renderer is None:
            self._renderer = net_renderer(self.files.net_file, tuple(self.possible_agents),
                                          self.render_width_px, self.render_color_by)
        statuses = [signal_status(a, *self._running[a], time_s) for a in self.possible_agents]
        vehicles, states = read_frame_state(self._sim, self._renderer.color_by,
                                            self._renderer.tls_ids)
        frame = self._renderer.draw(time_s, vehicles, states, statuses, self.render_title)
        self._current_frame = (time_s, frame)
        return frame

    def _capture(self, time_s: int) -> None:
        """Draw the frame of ``time_s`` (now) into :attr:`frames`, and hand it to
        :attr:`on_frame`."""
        frame = self._draw(time_s)
        self._frames.append(frame)
        self._frame_times.append(time_s)
        if self.on_frame is not None:
            self.on_frame(time_s, frame)

    def _capture_current(self) -> None:
        """Make sure :meth:`render` has the frame of now (the grid may miss a step's end); such
        a frame is not one of :attr:`frames` (they keep the grid's even spacing)."""
        now = self._sim.time_s
        if self._current_frame is None or self._current_frame[0] != now:
            self._draw(now)

    def _finish_episode(self) -> None:
        """Run the remaining seconds to ``end`` under the last plan, close, read the metrics."""
        sim = self._sim
        self._run_to(self.scenario.end_s, {}, None)
        if self.render_mode == "rgb_array":
            self._capture_current()
        self._final_lanes = self._read_lanes()
        cfg = sim.config
        self._close_sim()
        self._metrics = episode_metrics(cfg.tripinfo_file, self.scenario.begin_s,
                                        self.scenario.end_s, self.delta_s, cfg.statistics_file)
        self._done = True

    def _close_sim(self) -> None:
        sim, self._sim = getattr(self, "_sim", None), None
        if sim is not None:
            sim.close()


def _phase_at(segments: list[tuple[int, IntersectionProgram]], t: int) -> int:
    """The phase (position in its program) running at second ``t``: that of the last segment
    (cycle start, program) started at or before ``t`` (else the first), at ``t``'s position in
    its cycle."""
    start, run = next((sg for sg in reversed(segments) if sg[0] <= t), segments[0])
    return bisect.bisect_right(run.phase_ends_s, (t - start) % run.cycle_s)


def _whole_seconds(x: object) -> bool:
    """A whole number of seconds >= 1: an int (not a bool), or a float with no fraction."""
    if isinstance(x, (bool, np.bool_)):
        return False
    if isinstance(x, (int, np.integer)):
        return x >= 1
    if isinstance(x, (float, np.floating)):
        return bool(np.isfinite(x) and float(x).is_integer() and x >= 1)
    return False


def parallel_env(scenario: str | Scenario = "arterial5", **kwargs) -> CycleSignalEnv:
    """The parallel env (PettingZoo convention)."""
    return CycleSignalEnv(scenario, **kwargs)


def env(scenario: str | Scenario = "arterial5", **kwargs):
    """The AEC version, through PettingZoo's own conversion."""
    return parallel_to_aec(parallel_env(scenario, **kwargs))
