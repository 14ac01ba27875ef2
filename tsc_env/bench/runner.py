"""``tsc bench``'s runner: controllers and third-party agents on scenarios x seeds, on the
same terms (the tables and the figure are :mod:`tsc_env.bench.report`).

Each (scenario, controller, seed) episode runs in a worker process (spawn; libsumo allows one
simulation per process). Fixed-time controllers' plans (current, Webster, ``plan:PATH``) are made
once per scenario in the parent and sent to the workers. Results are written after every episode
(``results.json``, atomically), so an interrupted bench resumes where it stopped; a worker that dies
is replaced and its episodes retried. Outputs: ``table.md``, ``table.csv``, ``results.json``
(mean and std per metric) and ``waiting_time.png``.

Sensor faults (``faults=["outage:0.2", ...]``, ``tsc bench --faults``; :mod:`tsc_env.faults`): every
env episode runs with the fault model (and ``fault_fill``); each spec is its own set of rows.
Episode keys then carry the canonical spec and the fill (``arterial5|current|0|faults=outage:0.2|
fill=zeros``), so episodes with faults never mix with those without (whose keys stay
``scenario|controller|seed``); the tables get a ``faults`` column, and rows the realized
``missing_fraction`` (agent-decisions whose observation was missing). Fixed-time controllers do
not read observations, so faults leave them unchanged, by design; they still run. Controllers that
SUMO runs outside the env (``actuated``) cannot take camera faults and are refused with them.

Videos (``tsc bench --video DIR``, :func:`record_bench_videos`): after the episodes, one more
episode per (scenario, controller) on the first seed, with rendering on, written to
``DIR/<scenario>--<controller>.gif`` (or ``.mp4``), each in its own worker. They are extra
episodes: the tables come from the bench's own, unchanged. Controllers that SUMO runs outside the
env (``actuated``) have no frames and are skipped, said in the result.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Sequence
from pathlib import Path

from tsc_env.bench.report import episode_key, write_tables
from tsc_env.controllers import get_controller
from tsc_env.faults import FaultModel, parse_faults
from tsc_env.rollout import WorkerPool, run_controller
from tsc_env.scenarios import Scenario, get_scenario
from tsc_env.util import atomic_write_text
from tsc_env.video import VideoOptions, record_controller, require_mp4_writer


def run_bench_episode(scenario: str | Scenario, controller: str, seed: int,
                      plan_json: str | None = None, faults: str | None = None,
                      fault_fill: str = "zeros") -> dict:
    """One bench episode (in a worker): its metrics, plus the realized ``missing_fraction``
    with ``faults`` (a spec string, see :mod:`tsc_env.faults`)."""
    kwargs = {} if faults is None else {"faults": faults, "fault_fill": fault_fill}
    return run_controller(scenario, controller, seed, plan_json=plan_json, **kwargs).to_dict()


def fault_specs(faults: str | Sequence[str | None] | None) -> list[str | None]:
    """The bench's fault settings as canonical specs (``None``: no fault model; ``"none"`` is
    accepted for it), in order, without repeats; a malformed spec raises ``ValueError``."""
    if faults is None or isinstance(faults, (str, FaultModel)):
        faults = [faults]
    out: list[str | None] = []
    for f in faults:
        if isinstance(f, FaultModel):
            spec = None if f.spec == "none" else f.spec
        elif f is None or f == "none":
            spec = None
        else:
            spec = parse_faults(f).spec
        if spec not in out:
            out.append(spec)
    return out or [None]


def run_bench(scenarios: Sequence[str | Scenario], controllers: Sequence[str],
              seeds: Sequence[int], out_dir: str | Path, workers: int | None = None,
              max_retries: int = 3,
              progress: Callable[[str], None] | None = None,
              faults: str | Sequence[str | None] | None = None,
              fault_fill: str = "zeros") -> dict:
    """Run every episode not yet in ``out_dir/results.json``; write the tables; return them.

    ``faults``: one spec or several (each its own rows; ``None``/``"none"``: without faults).
    """
    from tsc_env.env import FAULT_FILLS

    specs = fault_specs(faults)
    if fault_fill not in FAULT_FILLS:
        raise ValueError(f"fault_fill={fault_fill!r}; valid: {FAULT_FILLS}")
    for c in controllers:
        if get_controller(c).outside_env is not None and any(f is not None for f in specs):
            raise ValueError(f"controller {c!r} runs outside the env (SUMO's own detectors), so "
                             f"camera faults {[f for f in specs if f]} cannot apply to it; bench "
                             "it without --faults")
    # each scenario resolved once (a name, a .sumocfg path or the Scenario itself); the tables
    # and results.json name it by the name given, or by its own name
    resolved = {(s if isinstance(s, str) else s.name): get_scenario(s) for s in scenarios}
    scenarios = list(resolved)
    for sc_name in scenarios:
        agents = resolved[sc_name].current_plan().tls_ids
        for f in specs:
            if f is not None:
                parse_faults(f).validate(agents)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "results.json"
    done: dict[str, dict] = json.loads(path.read_text())["episodes"] if path.exists() else {}
    plans: dict[tuple[str, str], str | None] = {}
    for sc_name in scenarios:
        sc = resolved[sc_name]
        for c in controllers:
            ctrl = get_controller(c)
            if ctrl.plan is not None and any(episode_key(sc_name, c, s, f, fault_fill) not in done
                                             for s in seeds for f in specs):
                plans[sc_name, c] = ctrl.plan(sc).to_json()
    todo = [(sc, c, s, f) for sc in scenarios for c in controllers for f in specs for s in seeds
            if episode_key(sc, c, s, f, fault_fill) not in done]

    def record(task, metrics):
        sc, c, s, f = task
        entry = {"scenario": sc, "controller": c, "seed": s}
        if f is not None:
            entry.update(faults=f, fault_fill=fault_fill)
        done[episode_key(sc, c, s, f, fault_fill)] = {**entry, **metrics}
        atomic_write_text(path, json.dumps({"episodes": done}, indent=1))
        if progress:
            progress(episode_key(sc, c, s, f, fault_fill))

    # kept workers: every episode's SUMO runs in a process of its own anyway (the env's default
    # backend, tsc_env.sim_process; SUMO's actuated control runs plain sumo), so an episode's
    # numbers never depend on what its worker ran before
    with WorkerPool(workers, max_retries=max_retries) as pool:
        pool.map(run_bench_episode,
                 [(resolved[sc], c, s, plans.get((sc, c)), f, fault_fill)
                  for sc, c, s, f in todo],
                 on_result=lambda i, metrics: record(todo[i], metrics))
    return write_tables(done, scenarios, controllers, seeds, out, faults=specs,
                        fault_fill=fault_fill)


VIDEO_FORMATS = ("gif", "mp4")
"""``tsc bench --video-format``: the videos' file type."""


def video_name(scenario_name: str, controller: str, fmt: str) -> str:
    """The file name of a bench video: ``<scenario>--<controller>.<fmt>``, each part with the
    characters a file name should not hold (``:``, ``/``, spaces) replaced by ``_``."""
    def slug(text: str) -> str:
        return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("_.") or "_"

    return f"{slug(scenario_name)}--{slug(controller)}.{fmt}"


def record_bench_videos(scenarios: Sequence[str | Scenario], controllers: Sequence[str],
                        seed: int, out_dir: str | Path, fmt: str = "gif",
                        options: VideoOptions | None = None, workers: int | None = None,
                        progress: Callable[[str], None] | None = None) -> list[dict]:
    """One video per (scenario, controller) of the episode on ``seed`` (see the module
    docstring), into ``out_dir``; one dict per pair: ``scenario``, ``controller`` and ``path``,
    ``frames`` (or ``skipped``: why there is no video)."""
    if fmt not in VIDEO_FORMATS:
        raise ValueError(f"video format {fmt!r}; valid: {VIDEO_FORMATS}")
    options = VideoOptions() if options is None else options
    out = Path(out_dir)
    if fmt == "mp4":
        require_mp4_writer("video format 'mp4'")
    resolved = {(s if isinstance(s, str) else s.name): get_scenario(s) for s in scenarios}
    rows, tasks = [], []
    for sc_name, sc in resolved.items():
        for c in controllers:
            ctrl = get_controller(c)
            row = {"scenario": sc_name, "controller": c}
            rows.append(row)
            if ctrl.outside_env is not None:
                row["skipped"] = ("SUMO runs this controller outside the env: no frames (watch it "
                                  "in sumo-gui)")
                if progress:
                    progress(f"{sc_name}|{c}")
                continue
            plan_json = ctrl.plan(sc).to_json() if ctrl.plan is not None else None
            path = out / video_name(sc.name, c, fmt)
            tasks.append((len(rows) - 1, (sc, c, int(seed), str(path), options, plan_json)))

    def done(i: int, result: dict) -> None:
        row = rows[tasks[i][0]]
        row.update(path=result["path"], frames=result["frames"])
        if progress:
            progress(f"{row['scenario']}|{row['controller']}")

    if tasks:
        out.mkdir(parents=True, exist_ok=True)
        with WorkerPool(workers, fresh_worker_per_task=True) as pool:
            pool.map(record_controller, [t for _, t in tasks], on_result=done)
    return rows
