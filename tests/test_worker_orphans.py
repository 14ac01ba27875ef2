"""A worker pool whose parent is killed leaves no worker running (``exit_with_parent``).

A real parent process runs :class:`tsc_env.rollout.WorkerPool` tasks that open an env and
would then sleep for a minute, writes its workers' pids and is SIGKILLed (only it, not its
process group, as a session's timeout or ``kill PID`` does); its spawned workers must be gone
within seconds, and their envs' work folders with them.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

PARENT = r"""
import os, sys, time
from pathlib import Path
from tsc_env.rollout import WorkerPool

def task(path):
    import dataclasses
    from tsc_env import CycleSignalEnv
    from tsc_env.scenarios import get_scenario
    sc = get_scenario("arterial5")
    env = CycleSignalEnv(dataclasses.replace(sc, end_s=sc.begin_s + 300, warmup_s=0))
    env.reset(seed=0)
    Path(path, f"{os.getpid()}.workdir").write_text(str(env._workdir))
    Path(path, f"{os.getpid()}.pid").write_text(str(os.getppid()))
    time.sleep(60)

if __name__ == "__main__":
    with WorkerPool(2) as pool:
        pool.map(task, [(sys.argv[1],), (sys.argv[1],)])
"""


def running(pid: int) -> bool:
    """The process exists and is not a zombie (exited, not yet reaped)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    stat = Path(f"/proc/{pid}/stat")
    try:
        return stat.read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, IndexError):
        return not stat.parent.parent.exists()  # no /proc: trust the signal


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX parent/child semantics")
def test_workers_exit_when_their_parent_is_killed(tmp_path):
    script = tmp_path / "parent.py"
    script.write_text(PARENT)
    proc = subprocess.Popen([sys.executable, str(script), str(tmp_path)], cwd=tmp_path)
    try:
        deadline = time.monotonic() + 60
        while len(list(tmp_path.glob("*.pid"))) < 2:
            assert time.monotonic() < deadline, "the workers did not start"
            assert proc.poll() is None, "the parent ended early"
            time.sleep(0.2)
        workers = [int(p.stem) for p in tmp_path.glob("*.pid")]
        assert all(int(Path(tmp_path, f"{w}.pid").read_text()) == proc.pid for w in workers)
        assert all(running(w) for w in workers)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        deadline = time.monotonic() + 15
        alive = workers
        while alive and time.monotonic() < deadline:
            time.sleep(0.3)
            alive = [w for w in alive if running(w)]
        assert not alive, f"workers {alive} outlived their killed parent"
        folders = [Path(p.read_text()) for p in tmp_path.glob("*.workdir")]
        assert len(folders) == 2 and not any(f.exists() for f in folders), folders
    finally:
        if proc.poll() is None:
            proc.kill()
        for p in tmp_path.glob("*.pid"):
            with contextlib.suppress(ProcessLookupError):
                os.kill(int(p.stem), signal.SIGKILL)
