"""Small generic helpers shared by both packages: atomic file writes and short reprs.

Kept apart from any domain module so that everything that writes results (plans, benchmark
JSON, datasets' metadata) writes them the same way, without importing the plan model.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import tempfile
import threading
from collections.abc import Callable
from multiprocessing.connection import wait
from pathlib import Path


def short_repr(value: object, limit: int = 60) -> str:
    """``repr`` of a value, cut short (a hostile file may hold megabytes in one field)."""
    try:
        text = repr(value)
    except ValueError:  # an int too long to print
        return f"<{type(value).__name__} too large to print>"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write a file so that readers see the old or the new content, never a partial one."""
    return _atomic_write(path, text, "w")


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """:func:`atomic_write_text` for bytes (e.g. a copy of a policy file)."""
    return _atomic_write(path, data, "wb")


def _atomic_write(path: str | os.PathLike, data: str | bytes, mode: str) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the file normal permissions
        with os.fdopen(fd, mode) as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def exit_with_parent(cleanup: Callable[[], None] | None = None) -> None:
    """End this pool worker soon after the process that started it is gone.

    A worker pool's processes outlive a parent killed by a signal (``kill``, a session's
    timeout): they go on running their tasks on the machine's cores, unseen. This starts a
    daemon thread that waits on the parent's :mod:`multiprocessing` sentinel (ready from the
    parent's death on, even one during this worker's start-up) and then exits at once
    (``os._exit``: the parent that would have taken the result is gone; results written
    atomically are whole or absent), after ``cleanup()`` (the pools' workers remove their envs'
    work folders). The pools' worker initializers call it; in a process that multiprocessing
    did not start it does nothing."""
    parent = mp.parent_process()
    if parent is None or parent.sentinel is None:
        return

    def watch() -> None:
        wait([parent.sentinel])
        if cleanup is not None:
            with contextlib.suppress(Exception):
                cleanup()
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()
