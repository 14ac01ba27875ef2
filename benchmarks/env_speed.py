"""Speed of the cycle-signal environment against SUMO stepped directly with libsumo, per map.

What it measures: one full episode of each scenario (default: ``arterial5`` and the RESCO maps
``cologne8``, ``ingolstadt7``, ``grid4x4``) in six ways, each run in its own fresh Python process
(libsumo allows one simulation per process), sequentially:

================= =============================================================================
``env``           :class:`tsc_env.env.CycleSignalEnv` with ``record_trace=False``: ``reset()``
                  and every ``step()`` to truncation, with seeded random actions from
                  ``action_space(agent).sample()`` (drawn before the clock starts)
``env_trace``     the same with ``record_trace=True``
``env_base``      ``env`` with the base plan's own greens as every action (diagnostic): SUMO then
                  carries the same traffic as in ``direct``, so the ratio is the env's own
                  overhead; random greens congest the net and make SUMO itself slower per second
``direct``        the env's own SUMO command (``env.sumo_config(seed).command(sumo_binary())``:
                  the same net, routes, base-plan additional file, options and tripinfo/
                  statistics outputs) started with ``libsumo.start`` and advanced with one
                  ``libsumo.simulationStep()`` per simulated second, reading nothing
``direct_replay`` the same command, advanced to the first decision in one call (as the env's
                  ``reset``) and then one ``libsumo.simulationStep()`` per second, installing
                  exactly the programs the env installed for the same random actions, at the
                  same seconds, reading nothing. The schedule (second, program) is recorded once
                  per scenario, before the timed runs, by an untimed env episode in its own
                  process (so own-mode maps, offsets and pending switches replay exactly)
``direct_bulk``   the same command advanced with a single ``libsumo.simulationStep(end)``
                  (reference only: SUMO's own speed with no per-second Python round trip)
================= =============================================================================

The clock covers starting SUMO, the warm-up, the episode and closing SUMO (which writes the
tripinfo/statistics files); for the env that is ``reset()`` plus all ``step()`` calls (the last
one also reads SUMO's tripinfo for the episode metrics) plus ``close()``. Building the env
(reading the net, writing the base-plan file) and importing libsumo happen before the clock
starts, in every mode. Simulated seconds are ``end - start`` of the SUMO run, warm-up included
(arterial5: 62700 -> 64800, 2100 s; the RESCO maps 3600 s, no warm-up), identical in all modes.
Each mode is repeated ``--repeats`` times (a fresh process each time); speeds use the best
(fastest) of the repeats, as ``timeit`` does, because on a shared VM noise only ever adds time.
Ratios are given against ``direct`` and against the libsumo run with the *same traffic*: random
greens congest the nets and SUMO itself gets slower, so ``env`` and ``env_trace`` are compared
with ``direct_replay`` and ``env_base`` with ``direct`` (the ``arrived`` column shows the
traffic is the same).

Targets (:data:`TARGETS`): ``env`` (traces off) at >= 0.9 of its same-traffic reference on
arterial5 and >= 0.8 on the RESCO maps; ``env_trace`` at >= 0.7 everywhere.

How to run (from the repository root; ``make bench`` does the same)::

    python benchmarks/env_speed.py                    # the four maps, seed 0, 3 repeats
    python benchmarks/env_speed.py --scenarios cologne8 --repeats 5 --json runs/speed.json
    python benchmarks/env_speed.py --profile --scenarios cologne8   # cProfile, traces off

It prints a table per map (mode, median and best wall s, median CPU s, sim-s per wall-s from the
best, ratios vs direct and vs the same-traffic reference, vehicles arrived) and the machine
(platform, CPU count, Python, ``sumo --version``), and writes the same, with every run's times
and the command line, to ``--json`` (default ``benchmarks/results/env_speed.json``, written
atomically; one entry per map under ``scenarios``). Exit status is 0 whether or not the targets
are met; the JSON says ``target_met`` per map. Within a map the modes' runs are interleaved (one
of each mode, then again) and never overlap; run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

from common import stamp, write_json

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # run as a plain script from a checkout
    sys.path.insert(0, str(REPO))

MODES = ("env", "env_trace", "env_base", "direct", "direct_replay", "direct_bulk")
REFERENCE = "direct"
SAME_TRAFFIC = {"env": "direct_replay", "env_trace": "direct_replay", "env_base": "direct"}
"""Each env mode's libsumo reference with identical traffic (the same executed plans)."""
DEFAULT_SCENARIOS = ("arterial5", "cologne8", "ingolstadt7", "grid4x4")
TARGETS = {"env": 0.8, "env_trace": 0.7}
"""Minimum ratio of each env mode to its same-traffic reference (the RESCO maps)."""
TARGETS_BY_SCENARIO = {"arterial5": {"env": 0.9, "env_trace": 0.7}}
"""Maps with their own targets (arterial5, the bundled scenario: traces off >= 0.9)."""


def targets_for(scenario: str) -> dict[str, float]:
    """The targets of ``scenario`` (:data:`TARGETS_BY_SCENARIO`, else :data:`TARGETS`)."""
    return TARGETS_BY_SCENARIO.get(scenario, TARGETS)


RESULT_TAG = "ENV_SPEED_RESULT "
DESCRIPTIONS = {
    "env": "env, record_trace=False, random actions",
    "env_trace": "env, record_trace=True, random actions",
    "env_base": "env, record_trace=False, base-plan greens",
    "direct": "libsumo, simulationStep() per second",
    "direct_replay": "libsumo, per second, installing env's random plans",
    "direct_bulk": "libsumo, one simulationStep(end)",
}


# -- one run (inside a fresh worker process) ---------------------------------------------------
def _make_env(scenario: str, seed: int, record_trace: bool = False):
    # Build the env *before* importing libsumo: ``import libsumo`` sets SUMO_HOME to the
    # sumo_data wheel (no bin/), after which tsc_env's sumo_binary() cannot find ``sumo``.
    from tsc_env.env import CycleSignalEnv

    return CycleSignalEnv(scenario, record_trace=record_trace, seed=seed)


def _random_actions(env, seed: int) -> list[dict]:
    """Seeded random actions for every cycle, drawn from each agent's action space."""
    if seed < 0:  # env_base: the base plan's own greens every cycle
        return [{a: env.base_plan[a].greens_s for a in env.possible_agents}] * env.n_cycles
    for i, agent in enumerate(env.possible_agents):
        env.action_space(agent).seed(seed + i)
    return [
        {a: env.action_space(a).sample() for a in env.possible_agents}
        for _ in range(env.n_cycles)
    ]


def run_env(scenario: str, seed: int, record_trace: bool, profiler=None,
            base_actions: bool = False) -> dict:
    env = _make_env(scenario, seed, record_trace)
    import libsumo  # noqa: F401 - imported before the clock, as in the direct modes

    from tsc_env.rollout import run_episode
    actions = _random_actions(env, -1 if base_actions else seed)
    sc = env.scenario
    if profiler is not None:
        profiler.enable()
    t0, c0 = time.perf_counter(), time.process_time()
    steps = []
    run_episode(env, lambda obs: actions[len(steps)], seed, on_step=steps.append)
    steps = len(steps)
    env.close()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if profiler is not None:
        profiler.disable()
    # the last boundary; SUMO itself ran on to ``end`` (the last step's tail, under the last plan)
    last = env.first_decision_s + env.n_cycles * env.decision_s
    if steps != env.n_cycles or env.time_s != last:
        raise RuntimeError(f"env episode ended at {env.time_s} after {steps} steps, expected "
                           f"{last} after {env.n_cycles}")
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "sim_s": sc.end_s - (sc.begin_s - env.warmup_s),
        "env_steps": steps,
        "vehicles_arrived": env.episode_metrics.to_dict().get("arrived"),
    }


def record_schedule(scenario: str, seed: int, path: str) -> None:
    """Run the env episode of ``env``/``env_trace`` (untimed) and pickle to ``path`` every
    program it installed, with the second it was installed at, and the first decision's time:
    what ``direct_replay`` installs."""
    import pickle

    from tsc_env.rollout import run_episode
    from tsc_env.simulation import Simulation

    env = _make_env(scenario, seed)
    actions = _random_actions(env, seed)
    installed: list[tuple[int, object]] = []
    original = Simulation.install_cycle

    def recording(sim, program):
        installed.append((sim.time_s, program))
        original(sim, program)

    Simulation.install_cycle = recording
    try:
        steps: list = []
        run_episode(env, lambda obs: actions[len(steps)], seed, on_step=steps.append)
    finally:
        Simulation.install_cycle = original
        env.close()
    with open(path, "wb") as f:
        pickle.dump({"first_decision_s": env.first_decision_s, "installs": installed,
                     "arrived": env.episode_metrics.arrived}, f)


def run_direct(scenario: str, seed: int, bulk: bool, schedule: str | None = None) -> dict:
    from tsc_env.simulation import Simulation, sumo_binary

    env = _make_env(scenario, seed)  # only for its SUMO command and files; never reset
    import libsumo
    cfg = env.sumo_config(seed)
    cmd = cfg.command(sumo_binary("sumo"))
    installs: list = []
    if schedule is not None:  # the env's installed programs for the same random actions
        import pickle

        with open(schedule, "rb") as f:
            recorded = pickle.load(f)
        installs = recorded["installs"]
    sim = Simulation(cfg)
    t0, c0 = time.perf_counter(), time.process_time()
    libsumo.start(cmd)
    if schedule is not None:
        sim._conn = libsumo  # install_cycle only; no reads
        now, i = recorded["first_decision_s"], 0
        calls = 0
        if now > cfg.begin_s:  # the env's reset: one call (none when it decides at begin)
            libsumo.simulationStep(now)
            calls = 1
        while now < cfg.end_s:
            while i < len(installs) and installs[i][0] == now:
                sim.install_cycle(installs[i][1])
                i += 1
            libsumo.simulationStep()
            calls += 1
            now += 1
        sim._conn = None
        if i != len(installs):
            raise RuntimeError(f"replay installed {i} of {len(installs)} programs")
    elif bulk:
        libsumo.simulationStep(cfg.end_s)
        calls = 1
    else:
        calls = 0
        for _ in range(cfg.begin_s, cfg.end_s):
            libsumo.simulationStep()
            calls += 1
    end_time = libsumo.simulation.getTime()
    libsumo.close()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if round(end_time) != cfg.end_s:
        raise RuntimeError(f"direct run ended at {end_time}, expected {cfg.end_s}")
    from tsc_env.metrics import episode_metrics  # after the clock: a same-traffic check

    sc = env.scenario
    arrived = episode_metrics(cfg.tripinfo_file, sc.begin_s, sc.end_s, env.delta_s,
                              cfg.statistics_file).arrived
    del env
    return {"wall_s": wall, "cpu_s": cpu, "sim_s": cfg.end_s - cfg.begin_s, "step_calls": calls,
            "vehicles_arrived": arrived}


def run_mode(mode: str, scenario: str, seed: int, schedule: str | None = None) -> dict:
    if mode == "env":
        return run_env(scenario, seed, record_trace=False)
    if mode == "env_trace":
        return run_env(scenario, seed, record_trace=True)
    if mode == "env_base":
        return run_env(scenario, seed, record_trace=False, base_actions=True)
    if mode == "direct":
        return run_direct(scenario, seed, bulk=False)
    if mode == "direct_bulk":
        return run_direct(scenario, seed, bulk=True)
    if mode == "direct_replay":
        if schedule is None:
            raise ValueError("direct_replay needs --schedule (recorded by --record-schedule)")
        return run_direct(scenario, seed, bulk=False, schedule=schedule)
    raise ValueError(f"mode={mode!r}; valid: {MODES}")


def _worker(mode: str, scenario: str, seed: int, schedule: str | None) -> None:
    result = run_mode(mode, scenario, seed, schedule)
    sys.stdout.flush()
    print(RESULT_TAG + json.dumps(result), flush=True)


def _run_script(args: list[str]) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(Path(__file__).resolve()), *args]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)


def _spawn(mode: str, scenario: str, seed: int, schedule: str | None = None) -> dict:
    """Run one mode once in a fresh interpreter and return its result."""
    args = ["--mode", mode, "--scenarios", scenario, "--seed", str(seed)]
    if schedule is not None:
        args += ["--schedule", schedule]
    proc = _run_script(args)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith(RESULT_TAG)]
    if proc.returncode != 0 or not lines:
        raise RuntimeError(f"mode {mode!r} on {scenario} failed (exit {proc.returncode}):\n"
                           f"{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}")
    return json.loads(lines[-1][len(RESULT_TAG):])


def _spawn_schedule(scenario: str, seed: int, path: str) -> None:
    """Record the env's install schedule for ``direct_replay`` in a fresh interpreter."""
    proc = _run_script(["--record-schedule", path, "--scenarios", scenario, "--seed", str(seed)])
    if proc.returncode != 0:
        raise RuntimeError(f"recording the schedule of {scenario} failed (exit "
                           f"{proc.returncode}):\n{proc.stderr[-4000:]}")


# -- machine, table, JSON ----------------------------------------------------------------------
def summarize(runs: dict[str, list[dict]]) -> dict[str, dict]:
    rows = {}
    for mode, results in runs.items():
        walls = [r["wall_s"] for r in results]
        cpus = [r["cpu_s"] for r in results]
        med = statistics.median(walls)
        sim_s = results[0]["sim_s"]
        rows[mode] = {
            "description": DESCRIPTIONS[mode],
            "wall_s": walls,
            "median_wall_s": med,
            "min_wall_s": min(walls),
            "cpu_s": cpus,
            "median_cpu_s": statistics.median(cpus),
            "sim_s": sim_s,
            # best-of-N, as timeit does: on a shared VM the noise only ever adds time
            "sim_s_per_wall_s": sim_s / min(walls),
            # CPU time of the process: what the sharing of the cores adds to the wall time
            # (waiting for a core) is not in it, so it is steadier on a busy machine
            "sim_s_per_cpu_s": sim_s / min(cpus),
            "extra": {k: v for k, v in results[0].items()
                      if k not in ("wall_s", "cpu_s", "sim_s")},
        }
    ref = rows.get(REFERENCE)
    for mode, row in rows.items():
        row["ratio_vs_direct"] = (row["sim_s_per_wall_s"] / ref["sim_s_per_wall_s"]
                                  if ref else None)
        same = rows.get(SAME_TRAFFIC.get(mode, ""))
        row["ratio_same_traffic"] = (row["sim_s_per_wall_s"] / same["sim_s_per_wall_s"]
                                     if same else None)
        row["ratio_same_traffic_cpu"] = (row["sim_s_per_cpu_s"] / same["sim_s_per_cpu_s"]
                                         if same else None)
    return rows


def print_report(report: dict, machine: dict) -> None:
    """One map's table, its verdicts and the machine (``machine``: stamp()'s machine and
    versions, for its platform, CPU count, Python and SUMO)."""
    rows = report["modes"]
    title = (f"env_speed: {report['scenario']}, seed {report['seed']}, "
             f"best of {report['repeats']}, {next(iter(rows.values()))['sim_s']} sim-s per run")
    verdicts = [f"{m}/{SAME_TRAFFIC[m]} (same traffic) = {rows[m]['ratio_same_traffic']:.3f} "
                f"(target >= {t}): {'met' if rows[m]['ratio_same_traffic'] >= t else 'NOT met'}"
                for m, t in report["targets"].items()
                if rows.get(m, {}).get("ratio_same_traffic") is not None]
    mline = (f"{machine['platform']} | {machine['cpu_count']} CPUs | {machine['python']} | "
             f"{machine['sumo']}")
    cells = [(m, r["description"], f"{r['median_wall_s']:.3f}", f"{r['min_wall_s']:.3f}",
              f"{r['median_cpu_s']:.3f}", f"{r['sim_s_per_wall_s']:.0f}",
              "-" if r["ratio_vs_direct"] is None else f"{r['ratio_vs_direct']:.3f}",
              "-" if r["ratio_same_traffic"] is None else f"{r['ratio_same_traffic']:.3f}",
              "-" if r["ratio_same_traffic_cpu"] is None else f"{r['ratio_same_traffic_cpu']:.3f}",
              str(r["extra"].get("vehicles_arrived", "-")))
             for m, r in rows.items()]
    header = ("mode", "what", "median wall s", "min wall s", "median CPU s", "sim-s / wall-s",
              "ratio vs direct", "ratio same traffic", "same traffic, CPU", "arrived")
    try:
        from rich.console import Console
        from rich.table import Table
    except ImportError:
        widths = [max(len(str(c[i])) for c in [header, *cells]) for i in range(len(header))]
        print(title)
        for c in [header, *cells]:
            print("  ".join(str(x).ljust(w) for x, w in zip(c, widths)))
        print("\n".join(verdicts) or "no target checked")
        print(f"machine: {mline}")
        return
    table = Table(title=title)
    for i, h in enumerate(header):
        table.add_column(h, justify="left" if i < 2 else "right")
    for c in cells:
        table.add_row(*c)
    console = Console(width=max(140, Console().width))
    console.print(table)
    console.print("\n".join(verdicts) or "no target checked", highlight=False)
    console.print(f"machine: {mline}", highlight=False)


def scenario_report(scenario: str, seed: int, repeats: int, runs: dict[str, list[dict]],
                    schedule_arrived: int | None) -> dict:
    """One map's entry of the JSON: its rows, ratios, targets and whether each is met."""
    rows = summarize(runs)
    targets = targets_for(scenario)
    ratios = {m: rows.get(m, {}).get("ratio_same_traffic") for m in targets}
    ratios_cpu = {m: rows.get(m, {}).get("ratio_same_traffic_cpu") for m in targets}
    met = {m: None if r is None else bool(r >= targets[m]) for m, r in ratios.items()}
    return {
        "scenario": scenario,
        "seed": seed,
        "repeats": repeats,
        "reference_mode": REFERENCE,
        "same_traffic_reference": SAME_TRAFFIC,
        "targets": targets,
        "ratios_same_traffic": ratios,
        "ratios_same_traffic_cpu": ratios_cpu,
        "target_met": (None if any(v is None for v in met.values())
                       else all(met.values())),
        "targets_met": met,
        "schedule_vehicles_arrived": schedule_arrived,
        "modes": rows,
    }


def profile_env(scenario: str, seed: int, top: int, record_trace: bool = False) -> None:
    """cProfile the timed part of one env episode: reset, steps, close."""
    import cProfile
    import pstats

    prof = cProfile.Profile()
    result = run_env(scenario, seed, record_trace=record_trace, profiler=prof)
    print(f"{scenario} env episode (traces {'on' if record_trace else 'off'}): "
          f"{result['wall_s']:.3f} s wall under cProfile (reset + steps + close only)")
    stats = pstats.Stats(prof).strip_dirs()
    stats.sort_stats("tottime").print_stats(top)
    stats.sort_stats("cumulative").print_stats(top)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenarios", nargs="+", default=list(DEFAULT_SCENARIOS),
                   help="maps to measure, one after the other (default: %(default)s)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--repeats", type=int, default=3, help="runs per mode (best reported)")
    p.add_argument("--json", default=str(REPO / "benchmarks" / "results" / "env_speed.json"),
                   help="where to write the results (default: %(default)s)")
    p.add_argument("--modes", default=",".join(MODES),
                   help=f"comma-separated subset of {','.join(MODES)}")
    p.add_argument("--profile", action="store_true",
                   help="instead: cProfile one env episode per map and print the top")
    p.add_argument("--trace", action="store_true", help="with --profile: record_trace=True")
    p.add_argument("--top", type=int, default=25, help="functions shown by --profile")
    p.add_argument("--mode", choices=MODES, help=argparse.SUPPRESS)  # internal: one worker run
    p.add_argument("--schedule", help=argparse.SUPPRESS)  # internal: direct_replay's schedule
    p.add_argument("--record-schedule", help=argparse.SUPPRESS)  # internal: write it
    args = p.parse_args(argv)

    if args.mode:
        _worker(args.mode, args.scenarios[0], args.seed, args.schedule)
        return 0
    if args.record_schedule:
        record_schedule(args.scenarios[0], args.seed, args.record_schedule)
        return 0
    if args.profile:
        for scenario in args.scenarios:
            profile_env(scenario, args.seed, args.top, record_trace=args.trace)
        return 0
    if args.repeats < 1:
        p.error("--repeats must be >= 1")
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    bad = [m for m in modes if m not in MODES]
    if bad:
        p.error(f"unknown modes {bad}; valid: {MODES}")

    import pickle
    import tempfile

    facts = stamp()  # the machine as it was at the start
    reports = {}
    with tempfile.TemporaryDirectory(prefix="env-speed-") as tmp:
        for scenario in args.scenarios:
            schedule, arrived = None, None
            if "direct_replay" in modes:
                schedule = str(Path(tmp) / f"{scenario}.schedule.pkl")
                _spawn_schedule(scenario, args.seed, schedule)
                with open(schedule, "rb") as f:
                    arrived = pickle.load(f)["arrived"]
            runs: dict[str, list[dict]] = {m: [] for m in modes}
            # Interleave the modes (env, env_trace, direct, ... then again) so that slow drift
            # of the machine affects every mode alike; never two runs at once.
            for rep in range(args.repeats):
                for m in modes:
                    r = _spawn(m, scenario, args.seed, schedule)
                    runs[m].append(r)
                    print(f"  {scenario} [{rep + 1}/{args.repeats}] {m:<13} {r['wall_s']:.3f} s "
                          f"wall, {r['cpu_s']:.3f} s CPU", file=sys.stderr)
            reports[scenario] = scenario_report(scenario, args.seed, args.repeats, runs, arrived)
            print_report(reports[scenario], {**facts["machine"], **facts["versions"]})
    report = {
        "benchmark": "env_speed",
        **facts,
        "seed": args.seed,
        "repeats": args.repeats,
        "targets": {"default": TARGETS, **TARGETS_BY_SCENARIO},
        "target_met": {sc: r["target_met"] for sc, r in reports.items()},
        "scenarios": reports,
    }
    write_json(args.json, report, indent=2)
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
