"""Ensembles of independently trained offline controllers against their members.

    python benchmarks/policy_ensembles.py --runs runs/s23/abl-x/x --groups 0,1000,2000 \\
        1,1001,2001 2,1002,2002 --iterations 4000 5000 6000 --seeds 20000 20001 20002 \\
        --out runs/s23/ens-val --json benchmarks/results/offline_ensembles_validation.json

A diagnostic for docs/offline.md ("Ensembles of training seeds"). ``--runs`` is a variant's
folder of ``benchmarks/offline_ablation.py`` (its ``seedN`` runs, each with its exported
checkpoints ``policy-NNNNNN.pt``); each ``--groups`` entry names the training seeds of one
ensemble. For every iteration, each group's checkpoints are joined into one controller
(:func:`tsc_algos.maddpg.policy.export_ensemble`: the members' mean greens on their median
cycle) and benched with its members on ``--seeds`` (``tsc_env.bench.run_bench``, resumable in
``--out``). The JSON holds every controller's mean waiting, and per iteration the mean over the
groups of the ensembles and of their members, the comparison the docs quote.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

from common import stamp, write_json

from tsc_algos.maddpg.policy import export_ensemble
from tsc_env.bench import run_bench


def member_path(runs: Path, seed: int, iteration: int) -> Path:
    return runs / f"seed{seed}" / f"policy-{iteration:06d}.pt"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--runs", required=True, help="a variant folder of offline_ablation.py")
    p.add_argument("--groups", nargs="+", required=True,
                   help="training seeds of each ensemble, comma-separated (e.g. 0,1000,2000)")
    p.add_argument("--iterations", type=int, nargs="+", required=True)
    p.add_argument("--seeds", type=int, nargs="+", required=True, help="SUMO seeds")
    p.add_argument("--scenario", default="arterial5")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", required=True, help="folder of the ensembles and the bench")
    p.add_argument("--json", default=None)
    p.add_argument("--no-members", action="store_true",
                   help="bench the ensembles only (the members' numbers left out)")
    args = p.parse_args()
    runs, out = Path(args.runs), Path(args.out)
    groups = [[int(s) for s in g.split(",")] for g in args.groups]
    for g in groups:
        if len(g) < 2:
            p.error(f"--groups {g}: an ensemble needs at least two training seeds")
    missing = [str(member_path(runs, s, it)) for g in groups for s in g for it in args.iterations
               if not member_path(runs, s, it).is_file()]
    if missing:
        p.error(f"checkpoints not found: {missing[:3]}{' ...' if len(missing) > 3 else ''}")
    out.mkdir(parents=True, exist_ok=True)
    ensembles = {}  # (group index, iteration) -> controller spec
    for it in args.iterations:
        for i, g in enumerate(groups):
            path = out / f"ensemble-{'-'.join(map(str, g))}-{it:06d}.pt"
            export_ensemble([member_path(runs, s, it) for s in g], path)
            ensembles[i, it] = f"policy:{path}"
    members = {} if args.no_members else {(s, it): f"policy:{member_path(runs, s, it)}"
                                          for g in groups for s in g for it in args.iterations}
    controllers = [*ensembles.values(), *members.values()]
    rows = run_bench([args.scenario], controllers, args.seeds, out / "bench",
                     workers=args.workers, progress=lambda key: print(key, flush=True))["rows"]
    waiting = {r["controller"]: r["waiting_time_s"]["mean"] for r in rows}
    table = {}
    for it in args.iterations:
        ens = [waiting[ensembles[i, it]] for i in range(len(groups))]
        row = {"ensembles": {",".join(map(str, g)): w for g, w in zip(groups, ens)},
               "ensemble_mean": statistics.mean(ens), "ensemble_pstdev": statistics.pstdev(ens)}
        line = (f"iteration {it}: ensembles {statistics.mean(ens):.2f} s (each "
                f"{', '.join(f'{w:.2f}' for w in ens)})")
        if members:
            mem = [statistics.mean(waiting[members[s, it]] for s in g) for g in groups]
            row |= {"members_mean": {",".join(map(str, g)): w for g, w in zip(groups, mem)},
                    "member_mean": statistics.mean(mem)}
            line += f", their members {statistics.mean(mem):.2f} s"
        table[str(it)] = row
        print(line)
    doc = {**stamp(), "scenario": args.scenario, "seeds": args.seeds, "groups": groups,
           "iterations": args.iterations, "by_iteration": table,
           "waiting_time_s": waiting}
    write_json(out / "ensembles.json", doc)
    if args.json:
        write_json(args.json, doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
