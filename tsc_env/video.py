"""Videos of episodes: the env's frames (:mod:`tsc_env.render`) written to a GIF, an MP4 or a
PNG still (``tsc evaluate --video``, ``tsc bench --video``; docs/render.md).

- ``.gif``: Pillow (no extra dependency). Every frame is mapped to one palette (the first
  frame's colours and the renderer's), so a GIF holds each frame in memory at one byte a pixel
  until it is written (about 0.5 MB a frame at 1280 px).
- ``.mp4``: H.264 through imageio-ffmpeg (streamed, frame by frame) or else moviepy; without
  either, :func:`check_video_path` refuses the path naming the package to install
  (``pip install 'tsc-rl[video]'``) before anything runs.
- ``.png``: one frame, the first in the window; the episode stops there.

:class:`VideoOptions` says which frames (every ``every_s`` seconds, within ``[from_s, to_s]``) at
which size and speed; :func:`record_plan` and :func:`record_controller` play one episode with
rendering on and write it. A recorded episode is the same episode as without rendering, bit for
bit (frames only read SUMO), but it is always an extra episode: the metrics that ``tsc
evaluate`` and ``tsc bench`` report come from their own runs, unchanged.
"""

from __future__ import annotations

import importlib.util
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from tsc_env.plan import SignalPlan
from tsc_env.plan.schedule import PlanSchedule
from tsc_env.render import (
    DEFAULT_RENDER_EVERY_S,
    DEFAULT_WIDTH_PX,
    SIGNAL_COLORS,
    SPEED_LUT,
    WAITING_LUT,
    check_color_by,
    check_render_every_s,
    check_width_px,
)
from tsc_env.scenarios import Scenario

VIDEO_SUFFIXES = (".gif", ".mp4", ".png")
"""The file types a video path may have."""

MP4_PACKAGES = ("imageio_ffmpeg", "moviepy")
"""The modules that can write an MP4, in the order they are tried."""


def mp4_writer() -> str | None:
    """The first of :data:`MP4_PACKAGES` that is installed, or ``None``."""
    return next((m for m in MP4_PACKAGES if importlib.util.find_spec(m) is not None), None)


def require_mp4_writer(what: str) -> str:
    """The installed MP4 writer (:func:`mp4_writer`), or ``ModuleNotFoundError`` saying that
    ``what`` needs one and which package to install."""
    writer = mp4_writer()
    if writer is None:
        raise ModuleNotFoundError(f"{what}: writing .mp4 needs imageio-ffmpeg or moviepy, "
                                  "neither is installed; pip install 'tsc-rl[video]' (or "
                                  "imageio-ffmpeg), or write a .gif")
    return writer


def check_video_path(path: str | os.PathLike, name: str = "--video") -> Path:
    """``path`` as a ``Path`` if its suffix is one of :data:`VIDEO_SUFFIXES` and, for
    ``.mp4``, an MP4 writer is installed; else ``ValueError`` (suffix) or
    ``ModuleNotFoundError`` (writer) naming ``name``, the value and what is valid."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"{name}={os.fspath(path)!r}; expected a file ending in .gif (Pillow), "
                         ".mp4 (imageio-ffmpeg or moviepy) or .png (one still frame)")
    if suffix == ".mp4":
        require_mp4_writer(f"{name}={os.fspath(path)!r}")
    return p


def _check_second(value: object, name: str) -> int | None:
    if value is None:
        return None
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 0:
        raise ValueError(f"{name}={value!r}; expected a simulation second >= 0 or None")
    return int(value)


@dataclass(frozen=True)
class VideoOptions:
    """Which frames of an episode a video shows, and how (checked at construction)."""

    every_s: int = DEFAULT_RENDER_EVERY_S
    """Simulation seconds between frames (the env's ``render_every_s``)."""
    fps: int = 10
    """Frames a second of the video (10 with 5-s frames: 50x the simulation's speed)."""
    width_px: int = DEFAULT_WIDTH_PX
    """Frame width (the env's ``render_width_px``)."""
    from_s: int | None = None
    """First simulation second shown (default: the episode's first decision)."""
    to_s: int | None = None
    """Last simulation second shown (default: the episode's end); the episode stops after it."""
    color_by: str = "speed"
    """Vehicle colours (the env's ``render_color_by``)."""

    def __post_init__(self) -> None:
        check_render_every_s(self.every_s, "every_s")
        if not isinstance(self.fps, (int, np.integer)) or isinstance(self.fps, bool) or not (
                1 <= self.fps <= 100):
            raise ValueError(f"fps={self.fps!r}; expected a whole number of frames a second "
                             "in [1, 100]")
        check_width_px(self.width_px, "width_px")
        check_color_by(self.color_by)
        lo, hi = _check_second(self.from_s, "from_s"), _check_second(self.to_s, "to_s")
        if lo is not None and hi is not None and hi < lo:
            raise ValueError(f"to_s={hi} is before from_s={lo}; expected from_s <= to_s")

    def env_kwargs(self) -> dict:
        """The env arguments that draw these frames."""
        return {"render_mode": "rgb_array", "render_every_s": int(self.every_s),
                "render_width_px": int(self.width_px), "render_color_by": self.color_by}


class VideoWriter:
    """Frames in, one file out (by the path's suffix, :func:`check_video_path`); the file is
    written atomically at :meth:`close` (MP4: streamed to a temporary file, renamed then)."""

    def __init__(self, path: str | os.PathLike, fps: int = 10,
                 from_s: int | None = None, to_s: int | None = None):
        self.path = check_video_path(path, "path")
        self.suffix = self.path.suffix.lower()
        self._mp4_writer = mp4_writer() if self.suffix == ".mp4" else None
        self.fps, self.from_s, self.to_s = int(fps), from_s, to_s
        self.n_frames = 0
        self._tmp = self.path.with_name(f".{self.path.stem}.tmp{self.suffix}")
        self._gif: list[Image.Image] = []
        self._palette: Image.Image | None = None
        self._mp4 = None
        self._frames: list[np.ndarray] = []  # moviepy's MP4: all frames at close
        self.closed = False

    @property
    def full(self) -> bool:
        """No later frame would be written: a still has its frame (frames after ``to_s`` are
        skipped by :meth:`add`; :func:`record_episode` stops the episode there)."""
        return self.suffix == ".png" and self.n_frames > 0

    def add(self, time_s: int, frame: np.ndarray) -> None:
        """Write ``frame`` (of simulation second ``time_s``) if it is in the window."""
        if (self.from_s is not None and time_s < self.from_s) or (
                self.to_s is not None and time_s > self.to_s) or self.full:
            return
        frame = np.ascontiguousarray(frame, dtype=np.uint8)
        if self.suffix == ".png":
            self._gif.append(Image.fromarray(frame))
        elif self.suffix == ".gif":
            self._gif.append(self._quantize(Image.fromarray(frame)))
        elif self._mp4_writer == "imageio_ffmpeg":
            self._send_mp4(frame)
        else:
            self._frames.append(frame)
        self.n_frames += 1

    def _quantize(self, img: Image.Image) -> Image.Image:
        """The frame in the video's one palette: the first frame's colours, with the
        renderer's vehicle and signal colours added (so later frames keep their colours)."""
        if self._palette is None:
            extra = np.concatenate([SPEED_LUT, WAITING_LUT,
                                    np.array(list(SIGNAL_COLORS.values()), np.uint8)])
            strip = np.repeat(extra[None], 4, axis=0)
            sample = Image.new("RGB", (max(img.width, strip.shape[1]), img.height + 4))
            sample.paste(img, (0, 0))
            sample.paste(Image.fromarray(strip), (0, img.height))
            self._palette = sample.quantize(colors=256, method=Image.Quantize.MEDIANCUT,
                                            dither=Image.Dither.NONE)
        return img.quantize(palette=self._palette, dither=Image.Dither.NONE)

    def _send_mp4(self, frame: np.ndarray) -> None:
        if self._mp4 is None:
            import imageio_ffmpeg

            h, w = frame.shape[:2]
            self._mp4 = imageio_ffmpeg.write_frames(
                str(self._tmp), (w, h), fps=self.fps, codec="libx264", pix_fmt_in="rgb24",
                pix_fmt_out="yuv420p", macro_block_size=16, ffmpeg_log_level="error")
            self._mp4.send(None)
        self._mp4.send(frame)

    def close(self) -> int:
        """Write the file (nothing when no frame came); the number of frames written."""
        if self.closed:
            return self.n_frames
        self.closed = True
        if self.n_frames == 0:
            return 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.suffix == ".png":
            self._gif[0].save(self._tmp, format="PNG", optimize=True)
        elif self.suffix == ".gif":
            first, *rest = self._gif
            first.save(self._tmp, format="GIF", save_all=True, append_images=rest,
                       duration=max(20, round(1000 / self.fps)), loop=0)
        elif self._mp4 is not None:
            self._mp4.close()
        else:
            from moviepy.video.io.ImageSequenceClip import ImageSequenceClip

            ImageSequenceClip(self._frames, fps=self.fps).write_videofile(
                str(self._tmp), codec="libx264", logger=None, audio=False)
        os.replace(self._tmp, self.path)
        self._gif, self._frames = [], []
        return self.n_frames

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, exc_type, *_) -> None:
        if exc_type is None:
            self.close()
        else:  # an episode that failed writes no file
            if self._mp4 is not None:
                self._mp4.close()
            self._tmp.unlink(missing_ok=True)
            self.closed = True


def record_episode(env, policy, seed: int, path: str | os.PathLike,
                   options: VideoOptions = VideoOptions()) -> dict:
    """Play one episode of ``policy`` in ``env`` (built with ``options.env_kwargs()``) and write
    its frames in the window to ``path``; the env stays open. Returns ``{"path", "frames",
    "seed", "metrics"}`` (``metrics``: the episode's, ``None`` when the window ended it early)."""
    if env.render_mode != "rgb_array":
        raise ValueError(f"record_episode needs an env with render_mode='rgb_array'; got "
                         f"{env.render_mode!r}")
    with VideoWriter(path, options.fps, options.from_s, options.to_s) as writer:
        env.on_frame = writer.add
        try:
            if hasattr(policy, "reset"):
                policy.reset()
            obs, _ = env.reset(seed=seed)
            while env.agents and not writer.full and not (
                    options.to_s is not None and env.time_s >= options.to_s):
                obs, *_ = env.step(policy(obs))
        finally:
            env.on_frame = None
    metrics = env.episode_metrics
    return {"path": str(writer.path), "frames": writer.n_frames, "seed": int(seed),
            "metrics": None if metrics is None else metrics.to_dict()}


def record_plan(scenario: str | Scenario, plan: SignalPlan | PlanSchedule | None, seed: int,
                path: str | os.PathLike, options: VideoOptions = VideoOptions(),
                title: str | None = None, **env_kwargs) -> dict:
    """:func:`record_episode` of a fixed-time plan or a schedule
    (:func:`tsc_env.rollout.plan_env`)."""
    from tsc_env.rollout import plan_env

    env, policy = plan_env(scenario, plan, **env_kwargs, **options.env_kwargs())
    try:
        if title is not None:
            env.render_title = title
        return record_episode(env, policy, seed, path, options)
    finally:
        env.close()


def record_controller(scenario: str | Scenario, controller: str, seed: int,
                      path: str | os.PathLike, options: VideoOptions = VideoOptions(),
                      plan_json: str | None = None, **env_kwargs) -> dict:
    """:func:`record_episode` of a controller spec in its env
    (:func:`tsc_env.rollout.controller_env`); the frames' header names it."""
    from tsc_env.controllers import get_controller
    from tsc_env.rollout import controller_env

    ctrl = get_controller(controller)
    if ctrl.outside_env is not None:
        raise ValueError(f"controller {controller!r} runs outside the env (SUMO's own logic): "
                         "the env cannot draw it; watch it in sumo-gui instead")
    plan = SignalPlan.from_json(plan_json) if plan_json else None
    env, policy = controller_env(scenario, ctrl, plan=plan, **env_kwargs,
                                 **options.env_kwargs())
    try:
        env.render_title = f"{env.scenario.name}  |  {controller}"
        return record_episode(env, policy, seed, path, options)
    finally:
        env.close()


def gui_screenshot(scenario: str | Scenario, path: str | os.PathLike, at_s: int, *,
                   seed: int = 0, plan: SignalPlan | None = None,
                   size_px: tuple[int, int] = (1000, 600),
                   centre_m: tuple[float, float] | None = None,
                   zoom_pct: float | None = None) -> Path:
    """A PNG of sumo-gui (``render_mode="human"``) showing the run of ``plan`` (default: the
    current plan) at the first decision boundary at or after simulation second ``at_s``
    (traci's ``gui.screenshot``, which sumo-gui writes during the next step, so the episode
    runs one more step); needs ``$DISPLAY`` (e.g. under ``xvfb-run -a``). ``centre_m`` (x, y
    metres) and ``zoom_pct`` (sumo-gui's zoom, 100 fits the net) move the view first."""
    from tsc_env.rollout import plan_env

    out = Path(path).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    env, policy = plan_env(scenario, plan, render_mode="human")
    try:
        obs, _ = env.reset(seed=seed)
        while env.agents and env.time_s < at_s:
            obs, *_ = env.step(policy(obs))
        if not env.agents:
            raise ValueError(f"at_s={at_s}: the episode ends before a step after it "
                             f"({env.scenario.end_s} s)")
        gui = env.simulation.conn.gui
        view = gui.getIDList()[0]
        if centre_m is not None:
            gui.setOffset(view, *centre_m)
        if zoom_pct is not None:
            gui.setZoom(view, zoom_pct)
        gui.screenshot(view, str(out), *size_px)
        env.step(policy(obs))
    finally:
        env.close()
    return out
