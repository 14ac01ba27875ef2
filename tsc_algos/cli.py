"""The ``tsc`` command. One home for the CLI.

Commands that only need the environment (``scenarios``, ``evaluate``) import no torch, so they work
on the base install; algorithm commands import their modules when they run.

    tsc scenarios
    tsc evaluate --scenario arterial5 --plan current [--seeds 10000 10001 10002] [--json]
    tsc evaluate --scenario arterial5 --plan current --seeds 10000 --video arterial5.gif
    tsc nes --scenario arterial5 --budget 600 --workers 2 --out runs/nes
    tsc bench --scenarios arterial5 cologne8 --controllers current webster actuated
    tsc bench --controllers current policy:runs/marl/policy.pt --faults outage:0.2 outage:0.5
    tsc bench --controllers current webster --seeds 10000 --video runs/bench/videos
    tsc data info runs/nes/dataset
    tsc train-offline --dataset runs/nes/dataset --base-plan runs/nes/plan.json --out runs/marl
    tsc train-offline --preset paper --dataset runs/nes/dataset --base-plan runs/nes/plan.json
    tsc pipeline --scenario arterial5 --out runs/pipeline
    tsc timespace --scenario arterial5 --plan current --out fig.png [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Collection, Mapping, Sequence
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn
from rich.table import Table

from tsc_algos.config_cli import add_config_options, config_from_args, with_default
from tsc_env.seeds import HELDOUT_SEEDS, VALIDATION_SEEDS

console = Console(stderr=True)


SCENARIO_HELP = ("a name (tsc scenarios), grid:RxC[:key=value...], or a path to a .sumocfg, with "
                 "an optional window: path.sumocfg:begin=0,end=3600,warmup=300")

def progress_bar(disable: bool = False) -> Progress:
    """The commands' progress bar (description, bar, done/total, elapsed) on stderr."""
    return Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                    TimeElapsedColumn(), console=console, disable=disable)


def _load_plan(spec: str, scenario):
    from tsc_env.plan import SignalPlan

    if spec == "current":
        return scenario.current_plan()
    return SignalPlan.load(spec)


def cmd_scenarios(args: argparse.Namespace) -> int:
    from tsc_env.scenarios import list_scenarios

    rows = [{"name": s.name, "env_id": s.env_id, "window_s": [s.begin_s, s.end_s],
             "warmup_s": s.warmup_s, "description": s.description} for s in list_scenarios()]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    table = Table(title="tsc scenarios")
    for col in ("name", "PettingZoo id", "window (s)", "warm-up (s)", "description"):
        table.add_column(col)
    for r in rows:
        table.add_row(r["name"], r["env_id"], f"{r['window_s'][0]}-{r['window_s'][1]}",
                      str(r["warmup_s"]), r["description"])
    Console().print(table)
    return 0


def _load_plan_or_schedule(spec: str, scenario):
    """``current``, a plan JSON file or a time-of-day schedule JSON file (``tsc search
    --periods``), by the file's ``format``."""
    from tsc_env.plan.schedule import PlanSchedule, is_schedule_file

    if spec != "current" and is_schedule_file(spec):
        return PlanSchedule.load(spec)
    return _load_plan(spec, scenario)


def _video_options(args: argparse.Namespace, path: str | Path, name: str):
    """``None`` without ``--video``; else the ``--video-*`` options as
    :class:`tsc_env.video.VideoOptions`, with ``path`` (what will be written) and the options
    checked, so a bad one is refused before any episode runs."""
    if args.video is None:
        return None
    from tsc_env.video import VideoOptions, check_video_path

    check_video_path(path, name)
    return VideoOptions(every_s=args.video_every_s, fps=args.video_fps,
                        width_px=args.video_width_px, from_s=args.video_from_s,
                        to_s=args.video_to_s)


def _record_evaluate_video(args: argparse.Namespace, scenario, plan, options) -> dict:
    """``tsc evaluate --video``: the first seed's episode, again, with rendering on, in a
    worker process (the reported metrics are the evaluation's own)."""
    from tsc_env.rollout import process_map
    from tsc_env.video import record_plan

    title = f"{scenario.name}  |  plan {args.plan}"
    return process_map(record_plan, [(scenario, plan, args.seeds[0], args.video, options,
                                      title)], workers=1)[0]


def cmd_evaluate(args: argparse.Namespace) -> int:
    from tsc_env.evaluation import evaluate_plan, summarize
    from tsc_env.metrics import METRIC_NAMES
    from tsc_env.scenarios import get_scenario

    video_options = _video_options(args, args.video, "--video")
    scenario = get_scenario(args.scenario)
    plan = _load_plan_or_schedule(args.plan, scenario)
    with progress_bar(disable=args.json) as bar:
        task = bar.add_task(f"{scenario.name}: {args.plan}", total=len(args.seeds))
        runs = evaluate_plan(scenario, plan, args.seeds, workers=args.workers,
                             progress=lambda _: bar.advance(task))
    summary = summarize(runs)
    video = None
    if video_options is not None:
        video = _record_evaluate_video(args, scenario, plan, video_options)
        console.print(f"video: {video['path']} ({video['frames']} frames, seed {video['seed']})")
    if args.json:
        doc = {"scenario": scenario.name, "plan": args.plan, "seeds": args.seeds,
               "runs": [{"seed": r.seed, **r.metrics.to_dict()} for r in runs],
               "summary": summary}
        if video is not None:
            doc["video"] = {k: video[k] for k in ("path", "frames", "seed")}
        print(json.dumps(doc, indent=2))
        return 0
    table = Table(title=f"{scenario.name}, plan {args.plan}, seeds {args.seeds}")
    table.add_column("metric")
    for r in runs:
        table.add_column(f"seed {r.seed}", justify="right")
    table.add_column("mean ± std", justify="right")
    for name in METRIC_NAMES:
        vals = [getattr(r.metrics, name) for r in runs]
        s = summary[name]
        table.add_row(name, *[f"{v:.2f}" for v in vals], f"{s['mean']:.2f} ± {s['std']:.2f}")
    Console().print(table)
    return 0


def _fixed_time_plan(spec: str, scenario):
    """A plan for ``tsc timespace`` and the start of ``tsc nes`` / ``tsc search``
    (:func:`tsc_env.controllers.fixed_time_plan`)."""
    from tsc_env.controllers import fixed_time_plan

    return fixed_time_plan(spec, scenario, name="--plan")


def cmd_timespace(args: argparse.Namespace) -> int:
    from tsc_env.scenarios import get_scenario
    from tsc_env.timespace import plot_timespace, time_space

    scenario = get_scenario(args.scenario)
    plan = _fixed_time_plan(args.plan, scenario)
    data = time_space(scenario, plan, seed=args.seed, begin_s=args.begin_s, end_s=args.end_s,
                      direction=args.direction, plan_name=Path(args.plan).name)
    out = plot_timespace(data, args.out)
    console.print(f"time-space diagram: {out} ({len(data.trajectories)} trajectories, "
                  f"{data.begin_s}-{data.end_s} s, {', '.join(data.directions)})")
    if args.json is not None:
        path = Path(args.json) if args.json else Path(args.out).with_suffix(".json")
        data.save_json(path)
        console.print(f"data: {path}")
    return 0


def cmd_nes(args: argparse.Namespace) -> int:
    from tsc_algos.nes.run import run_nes
    from tsc_algos.nes.trainer import NESConfig
    from tsc_env.scenarios import get_scenario

    scenario = get_scenario(args.scenario)
    config = config_from_args(NESConfig, args)
    evaluator = "ray" if args.ray or args.ray_address else args.evaluator
    base_plan = _fixed_time_plan(args.plan, scenario)
    with progress_bar() as bar:
        label = "NES" if config.method == "nes" else "CMA-ES"
        task = bar.add_task(f"{label} {scenario.name} (queries)", total=config.budget)

        def advance(row: dict) -> None:
            bar.update(task, completed=row["queries"],
                       description=f"{label} gen {row['generation']}: mean "
                       f"{row[f'mean_{config.fitness}']:.1f}, cycle {row['theta_cycle_s']:.0f} s")

        summary = run_nes(scenario, args.out, config, base_plan=base_plan,
                          evaluator=evaluator, workers=args.workers,
                          ray_address=args.ray_address, on_generation=advance,
                          record=not args.no_record, base_name=args.plan)
    cur, nes = summary["current"]["waiting_time_s"], summary["nes"]["waiting_time_s"]
    console.print(f"held-out seeds {summary['heldout_seeds']}: waiting {cur['mean']:.1f} s "
                  f"(base plan) -> {nes['mean']:.1f} s ({label}), "
                  f"{100 * summary['waiting_reduction']:.1f}% lower; outputs in {args.out}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from tsc_env.bench import fault_specs, record_bench_videos, run_bench

    specs = fault_specs(args.faults)  # a malformed spec stops here, before any episode
    video_options = _video_options(args, Path(args.video or ".") / f"video.{args.video_format}",
                                   "--video-format")
    total = len(args.scenarios) * len(args.controllers) * len(args.seeds) * len(specs)
    with progress_bar() as bar:
        task = bar.add_task("bench episodes", total=total)
        summary = run_bench(args.scenarios, args.controllers, args.seeds, args.out,
                            workers=args.workers,
                            progress=lambda key: bar.update(task, advance=1, description=key),
                            faults=specs, fault_fill=args.fault_fill)
    Console().print((Path(args.out) / "table.md").read_text())
    console.print(f"{len(summary['rows'])} rows; tables, JSON and plot in {args.out}")
    if video_options is not None:
        with progress_bar() as bar:
            task = bar.add_task("bench videos",
                                total=len(args.scenarios) * len(args.controllers))
            rows = record_bench_videos(
                args.scenarios, args.controllers, args.seeds[0], args.video,
                args.video_format, video_options, workers=args.workers,
                progress=lambda key: bar.update(task, advance=1, description=key))
        for row in rows:
            what = (f"{row['path']} ({row['frames']} frames)" if "path" in row
                    else f"no video: {row['skipped']}")
            console.print(f"video {row['scenario']} | {row['controller']}: {what}")
    return 0


def cmd_data_info(args: argparse.Namespace) -> int:
    from tsc_algos.data.dataset import OfflineDataset

    summary = OfflineDataset.open(args.path).summary()
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    table = Table(title=f"dataset {summary['root']}")
    table.add_column("field")
    table.add_column("value")
    for key in ("scenario", "agents", "n_greens", "episodes", "transitions", "sources",
                "cycle_s"):
        table.add_row(key, str(summary[key]))
    g = summary["reward_global"]
    table.add_row("reward_global", f"mean {g['mean']:.1f}, std {g['std']:.1f}, "
                                   f"median {g['median']:.1f}, [{g['min']:.1f}, {g['max']:.1f}]")
    for a, r in summary["reward_local"].items():
        table.add_row(f"reward_local {a}", f"mean {r['mean']:.1f}, median {r['median']:.1f}, "
                                           f"[{r['min']:.1f}, {r['max']:.1f}]")
    Console().print(table)
    return 0


def cmd_data_explore(args: argparse.Namespace) -> int:
    from tsc_algos.data.collect import explore
    from tsc_env.plan import SignalPlan

    ds = explore(args.out, args.scenario, SignalPlan.load(args.plan), args.episodes,
                 args.noise_s, workers=args.workers, shift_s=args.shift_s,
                 cycle_shift_s=args.cycle_shift_s, first_episode=args.first_episode)
    console.print(f"{len(ds.chunk_ids())} episodes in {ds.root} (merge it with the NES data: "
                  "tsc data merge)")
    return 0


def cmd_data_merge(args: argparse.Namespace) -> int:
    from tsc_algos.data.dataset import OfflineDataset

    ds = OfflineDataset.merge(args.out, [OfflineDataset.open(p) for p in args.sources])
    console.print(f"{len(ds.chunk_ids())} episodes in {ds.root}")
    return 0


def cmd_train_offline(args: argparse.Namespace) -> int:
    from tsc_algos.maddpg.trainer import OfflineConfig, OfflineTrainer, process_evaluator
    from tsc_algos.pipeline import choose_checkpoint
    from tsc_env.plan import SignalPlan
    from tsc_env.scenarios import get_scenario
    from tsc_env.util import atomic_write_bytes

    plan = SignalPlan.load(args.base_plan)
    cfg, note = config_from_args(OfflineConfig, args).for_plan(plan)
    if note:
        console.print(note)
    evaluate = (process_evaluator(get_scenario(args.scenario), args.workers or 2)
                if args.evaluate else None)
    trainer = OfflineTrainer(args.dataset, plan, cfg, args.out, evaluate_fn=evaluate,
                             validation_seeds=args.validation_seeds,
                             torch_threads=args.torch_threads)
    with progress_bar() as bar:
        task = bar.add_task("offline MADDPG", total=cfg.iterations,
                            completed=trainer.state.iteration)
        curve = trainer.train(progress=lambda it, logs: bar.update(task, completed=it))
    for row in curve:
        extra = (f", validation waiting {row['waiting_time_s']:.2f} s"
                 if "waiting_time_s" in row else "")
        console.print(f"iteration {row['iteration']}: loss_value {row['loss_value']:.4f}{extra}")
    final = Path(args.out) / "policy.pt"
    if args.evaluate:
        chosen = choose_checkpoint(curve)
        final = Path(args.out) / "chosen.pt"
        atomic_write_bytes(final, Path(chosen["policy"]).read_bytes())
        console.print(f"chosen: update {chosen['iteration']} (lowest validation waiting, seeds "
                      f"{list(args.validation_seeds)})")
    console.print(f"policy: {final} (use it as policy:PATH in tsc bench)")
    return 0


def pipeline_config_from_args(args: argparse.Namespace):
    """The :class:`~tsc_algos.pipeline.PipelineConfig` ``tsc pipeline``'s options describe
    (stage 2's from :class:`~tsc_algos.maddpg.trainer.OfflineConfig`'s options)."""
    from tsc_algos.maddpg.trainer import OfflineConfig
    from tsc_algos.pipeline import PipelineConfig

    return config_from_args(PipelineConfig, args, offline=config_from_args(OfflineConfig, args))


def cmd_pipeline(args: argparse.Namespace) -> int:
    from tsc_algos.pipeline import run_pipeline

    run_pipeline(args.scenario, args.out, pipeline_config_from_args(args),
                 workers=args.workers, progress=lambda msg: console.print(msg))
    Console().print((Path(args.out) / "report.md").read_text())
    return 0


ALGORITHM_COMMANDS = ("nes", "search", "train-offline", "pipeline")
"""Commands whose options are generated from config dataclasses (modules that import torch)."""


class _Parser(argparse.ArgumentParser):
    """Every option's help says its default (an option whose default is ``None`` or a flag's
    ``False`` has none to say); the subcommands' parsers are of this class too."""

    def add_argument(self, *args, **kwargs):
        default = kwargs.get("default")
        helptext = kwargs.get("help")
        if (args and str(args[0]).startswith("-") and not kwargs.get("required")
                and default not in (None, False, argparse.SUPPRESS)
                and "%(default)" not in (helptext or "") and helptext is not argparse.SUPPRESS):
            kwargs["help"] = with_default(helptext)
        return super().add_argument(*args, **kwargs)


def _add_preset_option(parser: argparse.ArgumentParser, presets: Mapping, preset: str,
                       default_help: str, paper_help: str) -> None:
    """``--preset NAME`` (``preset``, read before the parser is built, gives the other options'
    defaults); an unknown name is refused here, before anything runs."""
    if preset not in presets:
        raise SystemExit(f"tsc {parser.prog.split()[-1]}: error: --preset {preset!r}; valid: "
                         f"{sorted(presets)}")
    parser.add_argument("--preset", choices=sorted(presets), default=preset,
                        help=f"named settings, every option below defaults to the preset's: "
                             f"'default' ({default_help}) or 'paper' ({paper_help})")


def _whole(minimum: int) -> Callable[[str], int]:
    """An argparse type: a whole number >= ``minimum``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number >= {minimum}")
        return value

    return parse


def _add_video_options(p: argparse.ArgumentParser) -> None:
    """The options of the frames of ``--video`` (tsc_env.video.VideoOptions)."""
    from tsc_env.render import WIDTH_RANGE_PX
    from tsc_env.video import VideoOptions

    p.add_argument("--video-every-s", type=_whole(1), default=VideoOptions.every_s,
                   metavar="S", help="simulation seconds between frames")
    p.add_argument("--video-fps", type=_whole(1), default=VideoOptions.fps, metavar="N",
                   help="video frames a second (10 with 5-s frames: 50x the simulation's "
                        "speed)")
    p.add_argument("--video-width-px", type=_whole(WIDTH_RANGE_PX[0]),
                   default=VideoOptions.width_px, metavar="PX", help="frame width, pixels")
    p.add_argument("--video-from-s", type=_whole(0), default=None, metavar="T",
                   help="first simulation second shown (default: the first decision)")
    p.add_argument("--video-to-s", type=_whole(0), default=None, metavar="T",
                   help="last simulation second shown (default: the episode's end)")


def build_parser(commands: Collection[str] | None = None,
                 preset: str = "default") -> argparse.ArgumentParser:
    """The ``tsc`` parser. The options of the algorithm commands are generated from their config
    dataclasses (:mod:`tsc_algos.config_cli`: each default written once, in the dataclass), so
    building them imports torch: they are added for ``commands`` only (default: all), and
    :func:`main` asks for the command it runs, so that ``tsc scenarios`` never imports torch.
    ``preset``: the preset whose values are ``tsc pipeline``'s and ``tsc train-offline``'s
    defaults (``--preset``; :func:`parse_args` reads it first, so ``--help`` shows that
    preset's values and every option given beside it overrides it)."""
    options = set(ALGORITHM_COMMANDS if commands is None else commands)
    parser = _Parser(prog="tsc", description="Traffic-signal control over SUMO.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("scenarios", help="list the scenarios and their PettingZoo ids")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=cmd_scenarios)

    p = sub.add_parser("evaluate", help="evaluate a fixed-time plan on seeds")
    p.add_argument("--scenario", default="arterial5", help=SCENARIO_HELP)
    p.add_argument("--plan", default="current",
                   help="'current', a plan JSON file or a time-of-day schedule JSON file")
    p.add_argument("--seeds", type=int, nargs="+", default=list(HELDOUT_SEEDS),
                   help="SUMO seeds (default: the held-out seeds %(default)s, those the docs "
                        "report on)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: cores)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--video", default=None, metavar="PATH",
                   help="also render the first seed's episode (run once more, in a worker) to "
                        "PATH: .gif (Pillow), .mp4 (imageio-ffmpeg or moviepy: the video "
                        "extra) or .png (one still, the first frame of the window)")
    _add_video_options(p)
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("timespace", help="time-space diagram of a fixed-time plan along the "
                                         "arterial (signal bars, vehicle trajectories)")
    p.add_argument("--scenario", default="arterial5", help=SCENARIO_HELP)
    p.add_argument("--plan", default="current",
                   help="'current', a plan JSON file, webster or webster:greenwave")
    p.add_argument("--seed", type=int, default=0, help="SUMO seed (default 0)")
    p.add_argument("--begin-s", type=int, default=None,
                   help="window begin, simulation s (default: the scenario's begin, after the "
                        "warm-up)")
    p.add_argument("--end-s", type=int, default=None,
                   help="window end, simulation s (default: begin + 600, at most the "
                        "scenario's end)")
    p.add_argument("--direction", default="both",
                   help="the arterial direction whose trajectories and signals are drawn "
                        "(arterial5: eastbound, westbound) or 'both' (default)")
    p.add_argument("--out", default="timespace.png", help="the PNG to write")
    p.add_argument("--json", nargs="?", const="", default=None, metavar="PATH",
                   help="also write the data as JSON (default path: --out with .json)")
    p.set_defaults(func=cmd_timespace)

    p = sub.add_parser("bench", help="controllers/agents on scenarios x seeds -> tables, plot")
    p.add_argument("--scenarios", nargs="+", default=["arterial5"],
                   help="names (tsc scenarios) or .sumocfg paths (path.sumocfg:end=3600 sets "
                        "the window)")
    p.add_argument("--controllers", nargs="+", default=["current", "webster", "max-pressure",
                                                        "actuated", "random"],
                   help="current, webster[:greenwave], max-pressure, delay-based, actuated, "
                        "sotl[:THETA[,GAIN]], bounded-pressure[:plan=PATH,delta=S,scale=V,"
                        "cycle=C], cycle-adaptation[:unified|:coordinated] (SUMO's "
                        "tlsCycleAdaptation / tlsCoordinator), random, plan:PATH, policy:PATH, "
                        "policy-nofallback:PATH, "
                        "module:callable (callable(env) -> policy), or a name of the "
                        "tsc.controllers entry points")
    p.add_argument("--seeds", type=int, nargs="+", default=list(HELDOUT_SEEDS),
                   help="SUMO seeds (default: the held-out seeds %(default)s, those the docs "
                        "report on)")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--faults", nargs="+", default=None, metavar="SPEC",
                   help="camera outages in every env episode, one row set per spec: "
                        "outage:RATE[:len=L|:fixed=L], schedule:AGENT@FROM-TO[,...], joined by "
                        "'+'; 'none' for a set without faults (see tsc_env.faults)")
    p.add_argument("--fault-fill", choices=["zeros", "last"], default="zeros",
                   help="what a missing observation holds")
    p.add_argument("--out", default="runs/bench")
    p.add_argument("--video", default=None, metavar="DIR",
                   help="after the episodes, render one more per scenario and controller (the "
                        "first seed) to DIR/<scenario>--<controller>.gif (or --video-format); "
                        "the tables are unchanged")
    from tsc_env.bench.runner import VIDEO_FORMATS

    p.add_argument("--video-format", choices=VIDEO_FORMATS, default="gif",
                   help="the videos' file type (mp4: imageio-ffmpeg or moviepy, the video "
                        "extra)")
    _add_video_options(p)
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("train-offline", help="offline MADDPG from a dataset (no simulator; "
                                             "--preset default or paper)",
                       usage="tsc train-offline --dataset DIR --base-plan PLAN [--preset NAME] "
                             "[options]")
    if "train-offline" in options:
        from tsc_algos.maddpg.trainer import OFFLINE_PRESETS, OfflineConfig

        p.add_argument("--dataset", required=True)
        p.add_argument("--base-plan", required=True,
                       help="plan JSON the actions are bounded around")
        _add_preset_option(p, OFFLINE_PRESETS, preset, "the shipped recipe, as tsc pipeline's "
                           "stage 2", "the paper's MADDPG")
        add_config_options(p, OfflineConfig, defaults=OFFLINE_PRESETS[preset])
        p.add_argument("--evaluate", action="store_true",
                       help="evaluate each checkpoint on the validation seeds (SUMO in "
                            "separate processes) and copy the lowest-waiting one to "
                            "OUT/chosen.pt; waiting, delay and travel time per checkpoint in "
                            "curve.json")
        p.add_argument("--scenario", default="arterial5",
                       help="scenario the checkpoints are evaluated on")
        p.add_argument("--validation-seeds", type=int, nargs="+",
                       default=list(VALIDATION_SEEDS),
                       help="SUMO seeds of the checkpoints' evaluation, never the held-out ones")
        p.add_argument("--torch-threads", type=int, default=1,
                       help="torch intra-op threads (default: %(default)s; 1 beside SUMO "
                            "workers)")
        p.add_argument("--workers", type=int, default=None)
        p.add_argument("--out", default="runs/marl")
    p.set_defaults(func=cmd_train_offline)

    p = sub.add_parser("pipeline", help="plan search -> dataset -> offline MADDPG -> "
                                        "evaluation report (--preset default or paper)")
    if "pipeline" in options:
        from tsc_algos.maddpg.trainer import OfflineConfig
        from tsc_algos.pipeline import PRESETS, PipelineConfig

        p.add_argument("--scenario", default="arterial5", help=SCENARIO_HELP)
        _add_preset_option(p, PRESETS, preset, "CMA-ES with offsets, then the shipped offline "
                           "recipe", "the paper's NES, then its MADDPG")
        add_config_options(p, PipelineConfig, defaults=PRESETS[preset], exclude=("offline",))
        add_config_options(p.add_argument_group("stage 2 (tsc train-offline's options)"),
                           OfflineConfig, defaults=PRESETS[preset].offline, exclude=("seed",))
        p.add_argument("--workers", type=int, default=None)
        p.add_argument("--out", default="runs/pipeline")
    p.set_defaults(func=cmd_pipeline)

    p = sub.add_parser("data", help="offline datasets")
    data_sub = p.add_subparsers(dest="data_command", required=True)
    q = data_sub.add_parser("info", help="transitions, agents, plans, reward statistics")
    q.add_argument("path")
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=cmd_data_info)
    q = data_sub.add_parser("explore", help="episodes of a plan with per-cycle zero-sum noise "
                                            "(action diversity for the offline stage)")
    q.add_argument("--scenario", default="arterial5", help=SCENARIO_HELP)
    q.add_argument("--plan", required=True, help="plan JSON the noise is added around")
    q.add_argument("--episodes", type=int, default=100)
    q.add_argument("--noise-s", type=float, default=2.0,
                   help="standard deviation per green and cycle, seconds")
    q.add_argument("--shift-s", type=float, default=0.0,
                   help="standard deviation of a zero-sum shift per green drawn once per "
                        "episode (each episode its own plan), seconds; 0: none")
    q.add_argument("--cycle-shift-s", type=float, default=0.0,
                   help="standard deviation of a change of the shared cycle drawn once per "
                        "episode (each episode on its own cycle), seconds; 0: none")
    q.add_argument("--first-episode", type=int, default=0,
                   help="number of the first episode (episodes first..first+K-1, SUMO seeds "
                        "30000 + k): runs of other settings on other episodes, to merge")
    q.add_argument("--workers", type=int, default=None)
    q.add_argument("--out", required=True, help="dataset directory (resumes)")
    q.set_defaults(func=cmd_data_explore)
    q = data_sub.add_parser("merge", help="one dataset with every episode of the sources")
    q.add_argument("sources", nargs="+")
    q.add_argument("--out", required=True)
    q.set_defaults(func=cmd_data_merge)

    _add_search_parser(sub, "nes", options, "nes", "runs/nes",
                       "optimize the fixed-time plan with the paper's NES (--method cmaes for "
                       "CMA-ES; resumes from --out)")
    _add_search_parser(sub, "search", options, "cmaes", "runs/search",
                       "optimize the fixed-time plan with the best search measured (CMA-ES, "
                       "docs/nes.md; resumes from --out)", exclude=NES_ONLY)
    return parser


NES_ONLY = ("method", "pairs", "lr", "sampler", "other_scale")
""":class:`NESConfig` fields CMA-ES does not read: ``tsc search`` (CMA-ES only) has no option
for them."""


def _add_search_parser(sub, name: str, options: Collection[str], method: str, out: str,
                       help_text: str, exclude: Sequence[str] = ()) -> None:
    """``tsc nes`` (the paper's NES by default, ``--method cmaes``: CMA-ES) and ``tsc search``
    (CMA-ES): :class:`NESConfig`'s options, less ``exclude``, and a default method."""
    p = sub.add_parser(name, help=help_text)
    if name in options:
        from tsc_algos.nes.trainer import NESConfig

        p.add_argument("--scenario", default="arterial5", help=SCENARIO_HELP)
        p.add_argument("--plan", default="current",
                       help="starting plan: 'current', a plan JSON file, webster or "
                            "webster:greenwave (Webster's plan from a calibration run of the "
                            "current one)")
        add_config_options(p, NESConfig, exclude=exclude)
        p.add_argument("--evaluator", choices=["process", "sequential", "ray"],
                       default="process")
        p.add_argument("--workers", type=int, default=None)
        p.add_argument("--ray", action="store_true", help="evaluate with a local Ray")
        p.add_argument("--ray-address", default=None, help="join an existing Ray cluster")
        p.add_argument("--no-record", action="store_true",
                       help="do not record the queries into OUT/dataset")
        p.add_argument("--out", default=out)
        p.set_defaults(method=method)
    p.set_defaults(func=cmd_nes)


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """``argv`` parsed by the parser of its command only; for ``tsc pipeline`` and ``tsc
    train-offline`` the options' defaults are those of its ``--preset`` (read first)."""
    argv = list(argv)
    preset = "default"
    if argv[:1] in (["pipeline"], ["train-offline"]):
        pre = argparse.ArgumentParser(add_help=False)
        pre.add_argument("--preset", default="default")
        preset = pre.parse_known_args(argv[1:])[0].preset
    return build_parser(argv[:1], preset=preset).parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError, RuntimeError, ModuleNotFoundError) as exc:
        console.print(f"[red]error:[/red] {exc}")
        return 2


if __name__ == "__main__":
    sys.exit(main())
