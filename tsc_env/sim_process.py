"""libsumo in a process of its own for every run: the same numbers in any process history.

Why: a libsumo run can take another course than the same run in a fresh process once the process
has run SUMO before (docs/robustness.md, "Runs that depend on the process's history": on cologne1
one vehicle's yielding decision depends on where SUMO's objects land in memory; with address
randomisation off the courses repeat exactly). A run in a process that has never run SUMO is
always the fresh-process run, which is what plain ``sumo`` gives. The traci backend has that
property too, at about ten times libsumo's cost per call.

How (``backend="process"``, what ``backend="auto"`` picks where ``os.fork`` exists):

- For each run a **child is forked** (a few milliseconds) that serves one
  :class:`~tsc_env.simulation.Simulation` (libsumo) over a socket pair and exits at ``close``.
- It is forked from this process itself while this process has never started libsumo and runs
  a single Python thread (a worker of a pool, a script, the CLI: the common case); otherwise
  from a **zygote**, one helper process per client process, a fresh interpreter started at the
  first such run, that imports libsumo and never starts SUMO itself. Either way the child's
  memory has never held a SUMO run. (Forking a process with several Python threads could copy
  a lock another thread holds; the zygote has one thread.)
- The client holds a :class:`ProcessSimulation`, the same operations as ``Simulation``, each one
  message: a cycle of the env is a handful of messages (one per sampling step and per program
  installed), since the per-second loop (:meth:`Simulation.accumulate_edges`) runs in the child.

So several live runs per client process work (each is its own child: no traci needed), a SUMO
crash ends the child (the client gets a :class:`~tsc_env.simulation.SumoError`), and the runs'
numbers are those of a fresh process, bit for bit, whatever ran before. Direct reads for tools
(``ProcessSimulation.conn.vehicle.getSpeed(...)``) work as one message per call; results that are
not plain values (SWIG objects such as ``getAllProgramLogics``) cannot cross and raise.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import os
import signal
import socket
import subprocess
import sys
import threading
from collections.abc import Mapping, Sequence
from multiprocessing.connection import Connection
from multiprocessing.reduction import recv_handle, send_handle
from pathlib import Path

import numpy as np

from tsc_env.plan import IntersectionProgram
from tsc_env.render import read_signal_states, read_vehicles
from tsc_env.simulation import (
    FORK_AVAILABLE,
    LANE_QUEUE,
    Simulation,
    SimulationConfig,
    SumoError,
    libsumo_started,
    resolve_backend,
)

_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""Set to 1 in the zygote: no BLAS thread pool may exist when it forks (a child only adds
arrays)."""


def start_simulation(config: SimulationConfig) -> Simulation | ProcessSimulation:
    """A started run of ``config`` on its backend (resolved now:
    :func:`~tsc_env.simulation.resolve_backend`): a :class:`ProcessSimulation` for
    ``"process"``, else a :class:`~tsc_env.simulation.Simulation` (the same operations)."""
    backend = resolve_backend(config.backend)
    config = dataclasses.replace(config, backend=backend)
    if backend == "process":
        return ProcessSimulation(config).start()
    return Simulation(config).start()


# -- client side ------------------------------------------------------------------------------
class _Zygote:
    """The client's handle on its zygote process (started lazily, one per client process)."""

    def __init__(self) -> None:
        ours, theirs = socket.socketpair()
        package_root = str(Path(__file__).resolve().parent.parent)
        path = os.pathsep.join(p for p in (package_root, os.environ.get("PYTHONPATH")) if p)
        env = {**os.environ, **dict.fromkeys(_THREAD_VARS, "1"), "PYTHONPATH": path}
        self.process = subprocess.Popen(
            [sys.executable, "-c", "import sys; from tsc_env.sim_process import zygote_main; "
             "zygote_main(int(sys.argv[1]))", str(theirs.fileno())],
            pass_fds=(theirs.fileno(),), env=env, stdin=subprocess.DEVNULL)
        theirs.close()
        self.conn = Connection(ours.detach())
        self.lock = threading.Lock()

    def alive(self) -> bool:
        return self.process.poll() is None

    def fork(self) -> tuple[int, Connection]:
        """A new child of the zygote: its process id and its connection to this process."""
        with self.lock:
            self.conn.send("fork")
            pid = self.conn.recv()
            fd = recv_handle(self.conn)
        return pid, Connection(fd)


_ZYGOTE: _Zygote | None = None
_ZYGOTE_LOCK = threading.Lock()


def _forget_zygote() -> None:  # a forked client has its own zygote (the parent's socket is not its)
    global _ZYGOTE
    _ZYGOTE = None


if FORK_AVAILABLE:
    os.register_at_fork(after_in_child=_forget_zygote)


def _zygote() -> _Zygote:
    global _ZYGOTE
    with _ZYGOTE_LOCK:
        if _ZYGOTE is None or not _ZYGOTE.alive():
            _ZYGOTE = _Zygote()
        return _ZYGOTE


def _fork_child() -> tuple[int, Connection, bool]:
    """A child that serves one run: its process id, its connection, and whether it is this
    process's own child (forked from here; else the zygote's)."""
    if libsumo_started() or threading.active_count() > 1:
        return (*_zygote().fork(), False)
    pid, ours = _fork_server()
    return pid, Connection(ours.detach()), True


def _fork_server(*inherited: Connection) -> tuple[int, socket.socket]:
    """Fork a child that serves one run (:func:`_serve`) over a new socket pair: its process id
    and this side's socket. The child closes ``inherited`` (its parent's connections), ignores
    Ctrl-C (the client's to handle) and leaves without its parent's clean-up."""
    ours, theirs = socket.socketpair()
    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            for conn in inherited:
                conn.close()
            ours.close()
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGCHLD, signal.SIG_DFL)
            _serve(Connection(theirs.detach()))
            code = 0
        finally:
            os._exit(code)
    theirs.close()
    return pid, ours


def _reap(pid: int | None, wait: bool) -> None:
    """Collect an own child's exit status (no zombie left), waiting for it or not."""
    if pid is None:
        return
    with contextlib.suppress(ChildProcessError):
        os.waitpid(pid, 0 if wait else os.WNOHANG)


class _Remote:
    """``conn``-like access to the child's libsumo: ``remote.vehicle.getSpeed(v)`` is one
    message (``domain``: a libsumo domain such as ``"vehicle"``, or ``None`` for the module)."""

    def __init__(self, call, domain: str | None = None) -> None:
        self._call, self._domain = call, domain

    def __getattr__(self, name: str):
        if name.startswith("_"):
            raise AttributeError(name)
        if self._domain is None:
            import libsumo

            if isinstance(getattr(libsumo, name, None), type):  # a domain (vehicle, lane...)
                return _Remote(self._call, name)
        return functools.partial(self._call, "call", self._domain, name)


class ProcessSimulation:
    """A :class:`~tsc_env.simulation.Simulation` whose libsumo runs in a child of the zygote.

    The operations and their results are those of ``Simulation`` (the child runs one);
    :attr:`backend` is ``"process"``."""

    backend = "process"

    def __init__(self, config) -> None:
        self.config = config
        self.failure: str | None = None
        self.pid: int | None = None
        """The process id of the run's child."""
        self._own_pid: int | None = None
        """:attr:`pid` when the child is this process's own (to be reaped), else ``None``."""
        self._conn: Connection | None = None
        self._time_s: int | None = None

    # -- lifecycle -------------------------------------------------------------------------
    def start(self) -> ProcessSimulation:
        self.pid, self._conn, own = _fork_child()
        self._own_pid = self.pid if own else None
        self.failure = None
        try:
            self._request("start", dataclasses.replace(self.config, backend="libsumo"))
        except BaseException:  # SUMO's error, a missing input file: the child has left
            self._disconnect()
            raise
        return self

    @property
    def is_open(self) -> bool:
        return self._conn is not None and self.failure is None

    def close(self) -> None:
        """End the run (SUMO writes its output files) and let the child exit."""
        if self._conn is None:
            return
        try:
            if self.failure is None:
                self._request("close")
        finally:
            self._disconnect()

    def _disconnect(self) -> None:
        """Close the connection: the child exits (it has replied to ``close``, died, or sees
        the socket close); an own child is reaped."""
        conn, self._conn = self._conn, None
        if conn is not None:
            conn.close()
        pid, self._own_pid = self._own_pid, None
        _reap(pid, wait=True)

    def __enter__(self) -> ProcessSimulation:
        return self.start() if not self.is_open else self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # a dropped run: the child sees the socket close and exits
        conn = getattr(self, "_conn", None)
        with contextlib.suppress(Exception):  # also at interpreter exit, when globals are gone
            if conn is not None:
                conn.close()
            _reap(getattr(self, "_own_pid", None), wait=False)

    # -- messages --------------------------------------------------------------------------
    def _request(self, method: str, *args):
        """Send one operation to the child; its result, or its exception raised here."""
        if self._conn is None or self.failure is not None:
            if self.failure is not None:
                raise RuntimeError(f"this SUMO run ended with an error ({self.failure}); start a "
                                   "new run (env.reset())")
            raise RuntimeError("the simulation is not running; call start() first")
        try:
            self._conn.send((method, args))
            status, value, time_s, failure = self._conn.recv()
        except (EOFError, OSError) as exc:  # the child is gone: SUMO crashed or was killed
            self.failure = (f"SUMO's process died {_doing(method)} at t={self._time_s} s "
                            f"({type(exc).__name__}; SUMO's message, if any, is on stderr)")
            self._disconnect()
            raise SumoError(self.failure) from None
        except BaseException:  # interrupted between request and reply: the run is lost
            self.failure = f"interrupted {_doing(method)} at t={self._time_s} s"
            self._disconnect()
            raise
        self._time_s = time_s if time_s is not None else self._time_s
        if failure is not None:
            self.failure = failure
            self._disconnect()
        if status == "error":
            raise value
        return value

    def _call(self, kind: str, domain: str | None, name: str, *args):
        return self._request(kind, domain, name, args)

    @property
    def conn(self) -> _Remote:
        """libsumo in the child, one message per call (for tools that read SUMO directly)."""
        if not self.is_open:
            self._request("time_s")  # raises the reason
        return _Remote(self._call)

    # -- the operations of Simulation ------------------------------------------------------
    @property
    def time_s(self) -> int:
        """Current simulation time (kept from the child's last reply: no message)."""
        if not self.is_open:
            self._request("time_s")  # raises the reason
        return self._time_s

    def step(self, until_s: int | None = None) -> None:
        self._request("step", until_s)

    def accumulate_edge_halting(self, seconds: int, edge_ids: Sequence[str],
                                out: np.ndarray) -> None:
        self.accumulate_edges(seconds, edge_ids, {LANE_QUEUE: out})

    def accumulate_edges(self, seconds: int, edge_ids: Sequence[str],
                         outs: Mapping[int, np.ndarray]) -> None:
        """As :meth:`Simulation.accumulate_edges`: the child adds to copies of ``outs`` (the
        same additions in the same order), which are copied back."""
        done = self._request("accumulate_edges", seconds, tuple(edge_ids), dict(outs))
        for var, out in outs.items():
            out[...] = done[var]

    def watch_edges(self, edge_ids: Sequence[str], variables: Sequence[int]) -> None:
        self._request("watch_edges", tuple(edge_ids), tuple(variables))

    def subscribe_edges(self, edge_ids: Sequence[str], variables: Sequence[int]) -> None:
        self._request("subscribe_edges", tuple(edge_ids), tuple(variables))

    def install_cycle(self, program: IntersectionProgram) -> None:
        self._request("install_cycle", program)

    def signal_state(self, tls_id: str) -> str:
        return self._request("signal_state", tls_id)

    def read_lanes(self, lane_ids: Sequence[str]) -> np.ndarray:
        return self._request("read_lanes", tuple(lane_ids))

    def snapshot(self, color_by: str, tls_ids: Sequence[str]):
        """:func:`~tsc_env.render.read_frame_state` in the child: one message per frame."""
        return self._request("snapshot", color_by, tuple(tls_ids))


def _doing(method: str) -> str:
    return {"start": "while starting", "close": "while closing"}.get(method,
                                                                   f"during {method!r}")


# -- zygote and child side --------------------------------------------------------------------
def zygote_main(fd: int) -> None:
    """The zygote's loop: on each request fork a child that serves one run; exit when the
    client goes away. Never starts SUMO itself."""
    import libsumo  # noqa: F401  (loaded once here, shared by every child)

    signal.signal(signal.SIGCHLD, signal.SIG_IGN)  # children are reaped by the kernel
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the client's to handle
    conn = Connection(fd)
    while True:
        try:
            conn.recv()
        except (EOFError, OSError):
            return
        pid, ours = _fork_server(conn)
        conn.send(pid)
        send_handle(conn, ours.fileno(), pid)
        ours.close()


def _serve(conn: Connection) -> None:
    """The child's loop: one Simulation, one reply per request, until ``close`` or EOF."""
    import libsumo

    sim: Simulation | None = None
    while True:
        try:
            method, args = conn.recv()
        except (EOFError, OSError):
            break
        status, value = "ok", None
        try:
            if method == "start":
                sim = Simulation(args[0]).start()
            elif method == "close":
                sim.close()
            elif method == "time_s":
                value = sim.time_s
            elif method == "call":
                domain, name, call_args = args
                target = libsumo if domain is None else getattr(libsumo, domain)
                value = getattr(target, name)(*call_args)
            elif method == "accumulate_edges":
                seconds, edge_ids, outs = args
                sim.accumulate_edges(seconds, edge_ids, outs)
                value = outs
            elif method == "snapshot":
                color_by, tls_ids = args
                value = (read_vehicles(sim.conn, color_by), read_signal_states(sim.conn, tls_ids))
            else:
                value = getattr(sim, method)(*args)
        except BaseException as exc:  # everything reaches the client, SUMO's errors first
            status, value = "error", exc
        time_s = None
        if sim is not None and sim.is_open:
            time_s = round(libsumo.simulation.getTime())
        failure = None if sim is None else sim.failure
        try:
            conn.send((status, value, time_s, failure))
        except Exception as exc:  # a result or exception that does not pickle
            conn.send(("error", TypeError(f"{method} {args!r}: its result cannot be sent to the "
                                          f"client process ({exc}); use backend='libsumo'"),
                       time_s, failure))
        if method == "close" or (method == "start" and status == "error"):
            break
    if sim is not None and sim.is_open:
        sim.close()
