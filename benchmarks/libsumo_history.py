"""Does a libsumo run depend on what the process ran before? Plain libsumo, no tsc env.

For each map: one run in a fresh process (what plain ``sumo`` gives), then, in one process, a
60-s run of another map followed by ``--repeats`` full runs of the map; each run's tripinfo is
compared byte for byte (its header comment, which holds the date, left out). The command line is
the env's without its base-plan file: ``sumo -n NET -r ROUTES -b BEGIN -e END --seed 5
--time-to-teleport 300 --no-step-log --no-warnings --tripinfo-output FILE``.

    python benchmarks/libsumo_history.py                       # every bundled map, 10 repeats
    python benchmarks/libsumo_history.py --maps cologne1 --trace  # where the runs part

``--trace`` also records every vehicle's lane, position and speed each second in each run and
prints the first second where a run differs from the fresh one, and the vehicles that differ
then: the smallest reproduction (see docs/robustness.md, "Runs that depend on the process's
history").

Then the env's default backend, ``"process"`` (libsumo in a child forked from a process that
never ran SUMO, :mod:`tsc_env.sim_process`), both ways it forks: ``--repeats`` runs of the map's
:class:`~tsc_env.simulation.SimulationConfig` (the same window and seed, stepped to the end
through :class:`~tsc_env.sim_process.ProcessSimulation`) in a new process that never ran libsumo
(each child forked from that process), and as many after the in-process runs above (each child
forked from the zygote), each tripinfo compared with plain ``sumo`` run on the same command line
in a new process. Writes ``--json`` (default
``benchmarks/results/libsumo_history.json``) after each map, atomically; a rerun with the same
``--repeats`` resumes after the maps it holds.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile

from common import stamp, write_json

BUNDLED = ("arterial5", "cologne1", "cologne3", "cologne8", "ingolstadt1", "ingolstadt7",
           "ingolstadt21", "grid4x4", "arterial4x4")


def sumo_command(name: str, tripinfo: str, until_s: int | None = None) -> list[str]:
    """The plain SUMO command of ``name``'s window (``until_s``: only its first seconds)."""
    from tsc_env.scenarios import get_scenario

    sc = get_scenario(name)
    files = sc.files()
    end = sc.end_s if until_s is None else sc.start_s + until_s
    cmd = ["sumo", "-n", files.net_file, "-r", ",".join(files.route_files), "-b",
           str(sc.start_s), "-e", str(end), "--seed", "5", "--time-to-teleport", "300",
           "--no-step-log", "--no-warnings", "--tripinfo-output", tripinfo]
    if files.additional_files:
        cmd += ["-a", ",".join(files.additional_files)]
    return cmd


def run(name: str, until_s: int | None = None, trace: bool = False
        ) -> tuple[str, list | None]:
    """One libsumo run in this process: the hash of its tripinfo (and its per-second trace)."""
    import libsumo

    fd, tripinfo = tempfile.mkstemp(suffix=".xml")
    os.close(fd)
    cmd = sumo_command(name, tripinfo, until_s)
    end = float(cmd[cmd.index("-e") + 1])
    libsumo.start(cmd)
    seconds = []
    while libsumo.simulation.getTime() < end:
        libsumo.simulationStep()
        if trace:
            v = libsumo.vehicle
            seconds.append(tuple((i, v.getLaneID(i), round(v.getLanePosition(i), 6),
                                  round(v.getSpeed(i), 6)) for i in v.getIDList()))
    libsumo.close()
    with open(tripinfo, "rb") as f:
        body = f.read().split(b"-->")[-1]
    os.remove(tripinfo)
    return hashlib.md5(body).hexdigest(), (seconds if trace else None)


def process_config(name: str, tripinfo: str):
    """The map's window as a :class:`SimulationConfig` for the ``"process"`` backend."""
    from tsc_env.scenarios import get_scenario
    from tsc_env.simulation import SimulationConfig

    sc = get_scenario(name)
    files = sc.files()
    return SimulationConfig(files.net_file, tuple(files.route_files), sc.start_s, sc.end_s, seed=5,
                            additional_files=tuple(files.additional_files),
                            tripinfo_file=tripinfo, emissions=False, backend="process")


def tripinfo_hash(path: str) -> str:
    with open(path, "rb") as f:
        body = f.read().split(b"-->")[-1]
    os.remove(path)
    return hashlib.md5(body).hexdigest()


def process_runs(name: str, repeats: int) -> dict:
    """Plain ``sumo`` in a new process, then ``repeats`` runs through the process backend."""
    from tsc_env.sim_process import start_simulation
    from tsc_env.simulation import sumo_binary

    fd, tripinfo = tempfile.mkstemp(suffix=".xml")
    os.close(fd)
    cfg = process_config(name, tripinfo)
    subprocess.run(cfg.command(sumo_binary("sumo")), check=True, capture_output=True)
    plain = tripinfo_hash(tripinfo)
    runs = []
    for _ in range(repeats):
        sim = start_simulation(cfg)
        sim.step(cfg.end_s)
        sim.close()
        runs.append(tripinfo_hash(tripinfo))
    return {"plain_sumo": plain[:8], "process_backend": [h[:8] for h in runs],
            "equal_to_plain_sumo": sum(h == plain for h in runs)}


def first_difference(name: str, a: list, b: list) -> dict | None:
    """The first second where two traces differ, and up to four vehicles that differ then."""
    from tsc_env.scenarios import get_scenario

    start = get_scenario(name).start_s
    for k, (x, y) in enumerate(zip(a, b)):
        if x != y:
            dx, dy = {r[0]: r for r in x}, {r[0]: r for r in y}
            diff = [{"vehicle": i, "fresh": dx.get(i), "this run": dy.get(i)}
                    for i in sorted(set(dx) | set(dy)) if dx.get(i) != dy.get(i)]
            return {"time_s": start + k + 1, "vehicles": diff[:4]}
    return None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--maps", nargs="+", default=list(BUNDLED))
    p.add_argument("--repeats", type=int, default=10)
    p.add_argument("--trace", action="store_true")
    p.add_argument("--json", default="benchmarks/results/libsumo_history.json")
    p.add_argument("--fresh", help=argparse.SUPPRESS)  # internal: one run, print its hash
    p.add_argument("--direct", help=argparse.SUPPRESS)  # internal: process runs, print them
    args = p.parse_args(argv)
    if args.direct:
        print(json.dumps(process_runs(args.direct, args.repeats)))
        return 0
    if args.fresh:
        digest, seconds = run(args.fresh, trace=args.trace)
        print(json.dumps({"hash": digest, "trace": seconds}))
        return 0
    rows = {}
    if os.path.exists(args.json):  # resume: the maps a previous run of these settings finished
        with open(args.json) as f:
            done = json.load(f)
        if done.get("repeats") == args.repeats:
            rows = {k: v for k, v in done.get("maps", {}).items() if k in args.maps}
    for name in args.maps:
        if name in rows:
            continue
        out = subprocess.run([sys.executable, __file__, "--fresh", name]
                             + (["--trace"] if args.trace else []),
                             capture_output=True, text=True, check=True).stdout
        fresh = json.loads(out)
        run("cologne3" if name != "cologne3" else "arterial5", until_s=60)  # another map first
        runs = [run(name, trace=args.trace) for _ in range(args.repeats)]
        row = {"fresh": fresh["hash"][:8], "in_process": [h[:8] for h, _ in runs],
               "equal_to_fresh": sum(h == fresh["hash"] for h, _ in runs),
               "repeats": args.repeats}
        if args.trace:
            as_json = [json.loads(json.dumps(s)) for _, s in runs]  # tuples as the fresh's lists
            parts = [first_difference(name, fresh["trace"], s) for s in as_json]
            row["first_difference"] = next((d for d in parts if d is not None), None)
        print(f"{name}: {row['equal_to_fresh']}/{args.repeats} runs equal to a fresh process",
              flush=True)
        if row.get("first_difference"):
            print(f"  first difference: {row['first_difference']}", flush=True)
        out = subprocess.run([sys.executable, __file__, "--direct", name, "--repeats",
                              str(args.repeats)], capture_output=True, text=True, check=True)
        row["process_forked_here"] = json.loads(out.stdout)
        row["process_from_zygote"] = process_runs(name, args.repeats)
        for way in ("process_forked_here", "process_from_zygote"):
            print(f"  backend 'process' ({way}): {row[way]['equal_to_plain_sumo']}/"
                  f"{args.repeats} runs equal to plain sumo", flush=True)
        rows[name] = row
        write_json(args.json, {**stamp(), "repeats": args.repeats, "maps": rows})  # per map
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
