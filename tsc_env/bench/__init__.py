"""``tsc bench``: any controller on scenarios x seeds -> tables and a figure.

:mod:`~tsc_env.bench.runner` runs the episodes (resumable ``results.json``, worker processes)
and, with ``--video``, records one video per controller;
:mod:`~tsc_env.bench.report` turns them into ``table.md``, ``table.csv``, ``summary.json`` and
``waiting_time.png``.
"""

from tsc_env.bench.report import episode_key, plot_bars, summarize_episodes, write_tables
from tsc_env.bench.runner import (
    fault_specs,
    record_bench_videos,
    run_bench,
    run_bench_episode,
    video_name,
)

__all__ = ["episode_key", "fault_specs", "plot_bars", "record_bench_videos", "run_bench",
           "run_bench_episode", "summarize_episodes", "video_name", "write_tables"]
