"""One SUMO run: start, install cycle plans, step, read lanes, close. Nothing RL-specific.

libsumo runs SUMO inside a process and allows exactly one simulation per process: a second
``start`` would silently replace the first. :class:`Simulation` therefore keeps a process-wide
record of the live libsumo run and refuses to start another one while it is open (``"auto"`` here:
libsumo, or traci while a libsumo run is open). And a libsumo run can depend on what the process
ran before (docs/robustness.md). ``backend="process"`` (what ``"auto"`` means for the env, where
the platform can fork) runs each simulation's libsumo in a child process of its own
(:mod:`tsc_env.sim_process`, whose ``start_simulation`` starts a run on any backend), so every
run is a fresh-process run and several can be live at once. The ``traci`` backend (a SUMO
subprocess over a socket) allows several per process at roughly ten times the per-call cost.
Every backend gives the same numbers, bit for bit (in a fresh process, for ``"libsumo"``).

Installing a plan (measured on SUMO 1.28; the timing-audit tests in tests/test_env.py check it): at
the cycle boundary a new ``trafficlight.Logic`` with the program id that is *not* running (two ids
alternate) keeps the net's phase order, states and transitions with the new green durations;
``setProgramLogic`` stores it, ``setProgram`` switches to it (re-storing an id that is not active
does not activate it) and ``setPhase(tls, 0)`` restarts green 1's timer now. Called when ``time ==
T`` (before the step that simulates second T), vehicles see exactly what a plain SUMO run of the
same program would show.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import traci.constants as tc

from tsc_env.plan import IntersectionProgram, Phase

_LIVE_LIBSUMO: Simulation | None = None
"""The libsumo simulation that is open in this process, if any."""

_LIBSUMO_STARTED = False
"""Whether this process has started a libsumo run (then its memory holds a run's traces, and
:mod:`tsc_env.sim_process` forks its runs from a clean zygote instead of from this process)."""

BACKENDS = ("auto", "process", "libsumo", "traci")
"""``backend=``: ``"process"`` (libsumo in a process of its own for each run,
:mod:`tsc_env.sim_process`: the same numbers in any process history, several live runs per
process), ``"libsumo"`` (in this process: the fewest messages, one live run per process, and on
a few maps a run can depend on what the process ran before), ``"traci"`` (a SUMO subprocess over a
socket; several per process, ~10x the per-call cost), ``"auto"`` (``"process"`` where the
platform can fork; elsewhere libsumo for the first live run in the process, traci for the
others)."""


def check_backend(backend: object) -> str:
    """``backend`` if it is one of :data:`BACKENDS`, else a ``ValueError`` listing them."""
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}; valid: 'auto' ('process' where the platform "
                         "can fork), 'process' (libsumo in a process of its own for each run), "
                         "'libsumo' (in this process, one live simulation per process), 'traci' "
                         "(several per process, slower)")
    return backend


def libsumo_in_use() -> bool:
    """Whether a libsumo run is open in this process (then another needs traci)."""
    return _LIVE_LIBSUMO is not None


def libsumo_started() -> bool:
    """Whether this process has ever started a libsumo run (its memory then holds a run's
    traces)."""
    return _LIBSUMO_STARTED


def resolve_backend(backend: str) -> str:
    """The backend a run started now uses: ``"auto"`` is ``"process"`` where the platform can
    fork, else libsumo unless a libsumo run is open in this process, then traci; the others are
    themselves."""
    check_backend(backend)
    if backend != "auto":
        return backend
    return "process" if FORK_AVAILABLE else in_process_backend()


def in_process_backend() -> str:
    """The backend of a run in this process: libsumo, or traci while a libsumo run is open."""
    return "traci" if libsumo_in_use() else "libsumo"


FORK_AVAILABLE = hasattr(os, "fork")
"""Whether this platform can run the ``"process"`` backend (POSIX)."""


class SumoError(RuntimeError):
    """SUMO failed; the message carries SUMO's own words."""


class BackendFallbackWarning(UserWarning):
    """``backend="auto"`` ran a simulation with traci because a libsumo run was already open in
    the process (same numbers, slower per call)."""


def sumo_home() -> str:
    """SUMO's install directory, exported as SUMO_HOME when unset or without ``bin/sumo``.

    (``import libsumo`` points SUMO_HOME at the ``sumo_data`` package, which has no binaries.)
    """
    home = os.environ.get("SUMO_HOME")
    if not home or not (Path(home) / "bin" / "sumo").exists():
        import sumo

        home = sumo.SUMO_HOME
        os.environ["SUMO_HOME"] = home
    return home


def sumo_binary(name: str = "sumo") -> str:
    """Path of a SUMO executable (``sumo``, ``netconvert``, ``netgenerate``)."""
    path = Path(sumo_home()) / "bin" / name
    if path.exists():
        return str(path)
    found = shutil.which(name)
    if not found:
        raise FileNotFoundError(f"SUMO binary {name!r} not found under {sumo_home()}/bin")
    return found


EMISSIONS_DEVICE_ARGS = ("--device.emissions.probability", "1")
"""SUMO's emissions device on every vehicle. It only records: the traffic is unchanged (measured
on arterial5: the same tripinfo, attribute for attribute, apart from the device list)."""


@dataclass(frozen=True)
class SimulationConfig:
    """What one SUMO run needs. Times are simulation seconds."""

    net_file: str
    route_files: tuple[str, ...]
    begin_s: int
    end_s: int
    seed: int = 0
    additional_files: tuple[str, ...] = ()
    tripinfo_file: str | None = None
    statistics_file: str | None = None
    time_to_teleport_s: int = 300
    extra_args: tuple[str, ...] = ()
    backend: str = "libsumo"
    """One of :data:`BACKENDS` (``"auto"`` resolved when the run starts:
    :func:`resolve_backend`; the run's own is :attr:`Simulation.backend`; ``"process"`` runs
    through :func:`tsc_env.sim_process.start_simulation`)."""
    warnings: bool = False
    """SUMO's warnings (teleports, emergency braking) on stderr; errors always surface."""
    emissions: bool = True
    """SUMO's emissions device on every vehicle (tripinfo's ``<emissions>``: the emission
    metrics); it only records, the traffic is the same with or without it."""

    def __post_init__(self) -> None:
        check_backend(self.backend)

    def command(self, binary: str = "sumo") -> list[str]:
        """The SUMO command line; plain ``sumo`` with it runs the same simulation."""
        cmd = [binary, "-n", self.net_file, "--begin", str(self.begin_s), "--end", str(self.end_s),
               "--step-length", "1", "--seed", str(self.seed),
               "--time-to-teleport", str(self.time_to_teleport_s),
               "--no-step-log", "true", "--duration-log.disable", "true"]
        if self.route_files:
            cmd += ["-r", ",".join(self.route_files)]
        if self.additional_files:
            cmd += ["-a", ",".join(self.additional_files)]
        if self.tripinfo_file:
            cmd += ["--tripinfo-output", self.tripinfo_file,
                    "--tripinfo-output.write-unfinished", "true",
                    "--tripinfo-output.write-undeparted", "true"]
        if self.statistics_file:
            cmd += ["--statistic-output", self.statistics_file]
        if self.emissions:
            cmd += list(EMISSIONS_DEVICE_ARGS)
        if not self.warnings:
            cmd += ["--no-warnings", "true"]
        return cmd + list(self.extra_args)


@contextlib.contextmanager
def _capture_stderr() -> Iterator[list[str]]:
    """Capture what SUMO's C++ code writes to fd 2 (its error messages) and pass it on."""
    captured: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            text = tmp.read().decode(errors="replace")
            captured.append(text)
            if text.strip():
                sys.stderr.write(text)


def _exception_text(exc: BaseException) -> str:
    """An exception's message; libsumo sometimes raises a bare SWIG proxy whose ``str`` is only
    ``<libsumo.libsumo.TraCIException; proxy of <Swig Object ...> >`` (then: nothing)."""
    text = " ".join(str(exc).split())  # SUMO's messages may span lines
    return "" if "Swig Object" in text else text


@dataclass
class Simulation:
    """A live SUMO run (libsumo or traci) with the few operations the environment needs."""

    config: SimulationConfig
    _conn: object = field(default=None, init=False, repr=False)
    _program_flip: dict[str, int] = field(default_factory=dict, init=False, repr=False)
    _phases: dict[tuple[int, str], object] = field(default_factory=dict, init=False, repr=False)
    """The run's ``trafficlight.Phase`` objects by (duration, state), built once each: every
    installed program repeats the net's transitions and a few green durations."""
    _make_logic: Callable | None = field(default=None, init=False, repr=False)
    """The run's ``trafficlight.Logic`` maker (:func:`_logic_function`), made at the first
    install."""
    _now: int | None = field(default=None, init=False, repr=False)
    """Simulation time tracked on the Python side (error messages after SUMO died)."""
    failure: str | None = field(default=None, init=False)
    """Why the run ended early (SUMO's message), or ``None``; see :meth:`_fail`."""
    backend: str | None = field(default=None, init=False)
    """The backend of the run (``"libsumo"`` or ``"traci"``; ``config.backend`` resolved at
    :meth:`start`); ``None`` before the first start."""

    # -- lifecycle ---------------------------------------------------------------------------
    def start(self) -> Simulation:
        global _LIVE_LIBSUMO, _LIBSUMO_STARTED
        cfg = self.config
        if cfg.backend == "process":
            raise ValueError("backend='process' runs through tsc_env.sim_process."
                             "start_simulation(config) (a ProcessSimulation); a Simulation runs "
                             "in this process: 'libsumo', 'traci' or 'auto'")
        backend = in_process_backend() if cfg.backend == "auto" else cfg.backend
        for f in (cfg.net_file, *cfg.route_files, *cfg.additional_files):
            if not os.path.isfile(f):
                raise FileNotFoundError(f"SUMO input file not found (or not a file): {f}")
        sumo_home()
        cmd = cfg.command(sumo_binary("sumo"))
        if backend == "libsumo":
            if _LIVE_LIBSUMO is not None and _LIVE_LIBSUMO is not self:
                raise RuntimeError(
                    "libsumo runs one simulation per process and another one is open here "
                    f"({_LIVE_LIBSUMO.config.net_file}); close it first, use worker processes, "
                    "or pass backend='auto' or 'traci'")
            import libsumo

            _LIBSUMO_STARTED = True
            failed: Exception | None = None
            with _capture_stderr() as err:
                try:
                    libsumo.start(cmd)
                except Exception as exc:
                    failed = exc
            if failed is not None:  # ``err`` holds SUMO's stderr only once the capture ended
                self._conn = None
                raise SumoError(self._message(failed, err)) from None
            self._conn = libsumo
            _LIVE_LIBSUMO = self
        else:  # traci
            import traci

            label = f"tsc-{id(self)}"
            try:  # traci prints " Retrying in 1 seconds" while SUMO opens its port: not news
                with contextlib.redirect_stdout(io.StringIO()):
                    traci.start(cmd, label=label, stdout=subprocess.DEVNULL)
            except Exception as exc:
                raise SumoError(f"SUMO failed to start: {exc}") from None
            self._conn = traci.getConnection(label)
        self.backend = backend
        self._program_flip = {}
        self._phases = {}
        self._make_logic = None
        self._now = int(cfg.begin_s)
        self.failure = None
        return self

    @staticmethod
    def _message(exc: BaseException, captured: Sequence[str] = ()) -> str:
        lines: list[str] = []
        follows_error = False
        for raw in (ln for text in captured for ln in text.splitlines()):
            line = raw.strip()
            if line.startswith(("Error", "Quitting")):
                lines.append(line)
                follows_error = line.startswith("Error")
            elif follows_error and line and raw[:1].isspace():  # " In file '...'", " At line"
                lines[-1] += " " + line
            else:
                follows_error = False
        own = _exception_text(exc)
        return "; ".join([*lines, own] if own and own != "Process Error" else lines) or repr(exc)

    @property
    def is_open(self) -> bool:
        return self._conn is not None

    def close(self) -> None:
        """End the run; SUMO writes and closes its output files (tripinfo, statistics)."""
        global _LIVE_LIBSUMO
        conn, self._conn = self._conn, None
        if conn is None:
            return
        try:
            conn.close()
        except Exception as exc:  # the run is gone either way; say why
            raise SumoError(f"SUMO failed while closing: {exc}") from None
        finally:
            if _LIVE_LIBSUMO is self:
                _LIVE_LIBSUMO = None

    def __enter__(self) -> Simulation:
        return self.start() if not self.is_open else self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def conn(self):
        if self._conn is None:
            if self.failure is not None:
                raise RuntimeError(f"this SUMO run ended with an error ({self.failure}); start a "
                                   "new run (env.reset())")
            raise RuntimeError("the simulation is not running; call start() first")
        return self._conn

    # -- stepping ----------------------------------------------------------------------------
    @property
    def time_s(self) -> int:
        """Current simulation time: the next second to be simulated."""
        return round(self.conn.simulation.getTime())

    def step(self, until_s: int | None = None) -> None:
        """Simulate one second, or up to ``until_s`` (nothing when ``until_s`` is not after
        the current time); SUMO errors become :class:`SumoError`.

        ``simulationStep(t)`` runs to time ``t``, but ``simulationStep(0)`` (or any ``t`` not
        after now) means "one step" to SUMO: a window whose run starts at 0 s would otherwise
        start a second late."""
        conn = self.conn
        if until_s is not None and int(until_s) <= self.time_s:
            return
        try:
            conn.simulationStep(0.0 if until_s is None else float(until_s))  # seconds
        except Exception as exc:
            self._fail(exc, "during a simulation step")
        self._now = int(until_s) if until_s is not None else (self._now or 0) + 1

    def accumulate_edge_halting(self, seconds: int, edge_ids: Sequence[str],
                                out: np.ndarray) -> None:
        """Simulate ``seconds`` one by one, adding each second's halted vehicles per edge to
        ``out`` (vehicle-seconds). The edges must be subscribed with ``LANE_QUEUE``."""
        self.accumulate_edges(seconds, edge_ids, {LANE_QUEUE: out})

    def accumulate_edges(self, seconds: int, edge_ids: Sequence[str],
                         outs: Mapping[int, np.ndarray]) -> None:
        """Simulate ``seconds`` one by one, adding each second's value of every variable ``var``
        per edge to ``outs[var]``: ``LANE_QUEUE`` gives halted vehicle-seconds (as
        :meth:`accumulate_edge_halting`), ``EDGE_CO2`` the CO2 emitted (mg: SUMO's mg/s times
        the 1-s step). Prepare the edges first with :meth:`watch_edges` (or
        :meth:`subscribe_edges`) for every variable of ``outs``.

        How each second is read depends on the backend (the values are the same: a subscription
        result is the getter's value computed at the end of the step): libsumo calls SUMO's
        getter of each edge directly (:func:`_edge_getter`), about 0.35 us an edge on the
        project's VM against about 3 us an edge for the subscription (computed inside the step,
        then copied into a dict of dicts per second); traci reads the one subscription message
        per second (a getter per edge would be a socket round trip each)."""
        conn = self.conn
        n = len(edge_ids)
        getters = ([(_edge_getter(conn, var), out) for var, out in outs.items()]
                   if self.backend == "libsumo" and all(v in EDGE_GETTERS for v in outs) else None)
        done = 0
        try:
            if getters is not None:
                step = _step_function(conn)
                for _ in range(seconds):
                    step(0.0)
                    done += 1  # the seconds simulated, for the error message
                    for get, out in getters:
                        out += np.fromiter(map(get, edge_ids), np.float64, n)
            else:
                step, read = conn.simulationStep, conn.edge.getAllSubscriptionResults
                for _ in range(seconds):
                    step()
                    done += 1
                    res = read()
                    for var, out in outs.items():
                        out += np.fromiter((res[e][var] for e in edge_ids), np.float64, n)
        except Exception as exc:
            self._now = (self._now or 0) + done
            self._fail(exc, "during a simulation step")
        self._now = (self._now or 0) + seconds

    def _fail(self, exc: BaseException, what: str) -> None:
        """Close the broken run and raise :class:`SumoError` with SUMO's words and the time.

        Afterwards :attr:`failure` holds the message and every call that needs the run says the
        run ended with that error (instead of an unrelated libsumo/traci error)."""
        msg = _exception_text(exc) or f"{type(exc).__name__} (SUMO's message, if any, is on stderr)"
        when = self._last_time()
        self.failure = f"SUMO failed {what} at t={when}: {msg}"
        with contextlib.suppress(Exception):
            self.close()
        raise SumoError(self.failure) from None

    def _last_time(self) -> str:
        try:
            return f"{self._conn.simulation.getTime():.0f} s"
        except Exception:  # SUMO is gone: the last time the Python side knows
            return f"{self._now} s" if self._now is not None else "?"

    # -- signals -----------------------------------------------------------------------------
    def install_cycle(self, program: IntersectionProgram) -> None:
        """Start ``program`` at green 1 now; call exactly at the cycle boundary."""
        tl = self.conn.trafficlight
        flip = self._program_flip.get(program.tls_id, 0)
        self._program_flip[program.tls_id] = 1 - flip
        if self._make_logic is None:
            self._make_logic = _logic_function(self.conn)
        logic = self._make_logic(f"tsc-{flip}", [self._phase(tl, p) for p in program.phases])
        try:
            tl.setProgramLogic(program.tls_id, logic)
            tl.setProgram(program.tls_id, logic.programID)
            tl.setPhase(program.tls_id, 0)
        except Exception as exc:
            self._fail(exc, f"installing the plan of intersection {program.tls_id!r}")

    def _phase(self, tl, phase: Phase):
        """The ``tl.Phase`` of ``phase`` (seconds, state), from this run's cache: nothing changes
        a Logic's phases (``setProgramLogic`` copies them into SUMO's program), so one object
        serves every program that has that phase."""
        key = (phase.duration_s, phase.state)
        made = self._phases.get(key)
        if made is None:
            made = self._phases[key] = tl.Phase(float(phase.duration_s), phase.state)
        return made

    def signal_state(self, tls_id: str) -> str:
        return self.conn.trafficlight.getRedYellowGreenState(tls_id)


    # -- reading the network -----------------------------------------------------------------
    def subscribe_edges(self, edge_ids: Sequence[str], variables: Sequence[int]) -> None:
        """Subscribe every edge to ``variables`` (SUMO then computes them in every step)."""
        for edge in edge_ids:
            self.conn.edge.subscribe(edge, list(variables))

    def watch_edges(self, edge_ids: Sequence[str], variables: Sequence[int]) -> None:
        """Prepare :meth:`accumulate_edges` for ``variables`` on ``edge_ids``: with libsumo and
        variables that have a direct getter (:data:`EDGE_GETTERS`) nothing is needed (the getters
        are called after each step); otherwise the edges are subscribed (:meth:`subscribe_edges`).
        A subscription costs SUMO its computation every step whether or not it is read, so
        libsumo runs keep none."""
        if self.backend == "libsumo" and all(v in EDGE_GETTERS for v in variables):
            return
        self.subscribe_edges(edge_ids, variables)

    def read_lanes(self, lane_ids: Sequence[str]) -> np.ndarray:
        """[L, 4] queue, vehicles, mean speed (m/s), waiting (s) of the lanes, read now.

        Direct getters: cheaper than keeping a lane subscription computed every second when the
        lanes are only needed at sampling instants (with libsumo, SWIG's own functions:
        :func:`fast_getter`).
        """
        conn = self.conn
        get = [fast_getter(conn, "lane", name) for name in LANE_GETTERS]
        try:
            cols = [np.fromiter(map(g, lane_ids), np.float64, len(lane_ids)) for g in get]
        except Exception as exc:
            self._fail(exc, "reading lanes")
        return np.stack(cols, axis=1).astype(np.float32).reshape(len(lane_ids), 4)


LANE_QUEUE = tc.LAST_STEP_VEHICLE_HALTING_NUMBER
"""Vehicles with speed < 0.1 m/s on the lane (SUMO's halting definition)."""

EDGE_CO2 = tc.VAR_CO2EMISSION
"""CO2 emitted on the edge by its vehicles in the last step, mg/s (SUMO's emission model of each
vehicle's type; the emissions device is not needed for it)."""

EDGE_GETTERS: dict[int, str] = {LANE_QUEUE: "getLastStepHaltingNumber", EDGE_CO2: "getCO2Emission"}
"""The edge variables :meth:`Simulation.accumulate_edges` reads, and the getter of each (the same
function SUMO's subscription calls for that variable, so the same value)."""

LANE_GETTERS = ("getLastStepHaltingNumber", "getLastStepVehicleNumber", "getLastStepMeanSpeed",
                "getWaitingTime")
"""The lane getters of :meth:`Simulation.read_lanes`, in the order of its columns."""


def fast_getter(conn, domain: str, name: str):
    """``conn.<domain>.<name>``; with libsumo the SWIG function it wraps,
    ``libsumo._libsumo.<domain>_<name>`` (the same C++ call without the Python-level wrapper:
    0.35 against 1 us a call, measured on the project's VM), where that module has it."""
    raw = getattr(getattr(conn, "_libsumo", None), f"{domain}_{name}", None)
    return raw if callable(raw) else getattr(getattr(conn, domain), name)


def _edge_getter(conn, variable: int):
    """The per-edge getter of subscription variable ``variable`` (:data:`EDGE_GETTERS`)."""
    return fast_getter(conn, "edge", EDGE_GETTERS[variable])


def _logic_function(conn) -> Callable:
    """``make(program_id, phases)``: a static ``trafficlight.Logic`` (type 0, current phase 0)
    with ``phases``. With libsumo the Logic is made empty and handed the phases by SWIG's own
    setter, ``libsumo._libsumo.TraCILogic_phases_set``, where that module has it: libsumo's Python
    wrapper of the constructor would rebuild every phase from its six attributes (50 against 270
    us for a 16-phase program, measured on the project's VM). Otherwise the plain constructor."""
    tl = conn.trafficlight
    set_phases = getattr(getattr(conn, "_libsumo", None), "TraCILogic_phases_set", None)
    if not callable(set_phases):
        return lambda program_id, phases: tl.Logic(program_id, 0, 0, phases)

    def make(program_id: str, phases: list) -> object:
        logic = tl.Logic(program_id, 0, 0, [])
        set_phases(logic, phases)
        return logic

    return make


def _step_function(conn):
    """``conn.simulationStep``; with libsumo the SWIG step itself (``simulationStep`` only adds
    libsumo's step-listener hook, and the env registers no listener)."""
    raw = getattr(getattr(conn, "_libsumo", None), "simulation_step", None)
    return raw if callable(raw) else conn.simulationStep
