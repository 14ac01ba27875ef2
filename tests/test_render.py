"""Rendering (``tsc_env.render``, ``tsc_env.video``): frames drawn from real SUMO runs on short
windows, what they show checked against SUMO and the plan, the run unchanged by them, sumo-gui
under Xvfb, RecordVideo, and ``tsc evaluate --video`` / ``tsc bench --video``."""

from __future__ import annotations

import bisect
import dataclasses
import json
import os
import shutil
import subprocess

import numpy as np
import pytest
from PIL import Image

from tsc_env.controllers import FixedTimePolicy
from tsc_env.env import CycleSignalEnv
from tsc_env.network import is_green_state
from tsc_env.render import (
    SIGNAL_COLORS,
    SPEED_LUT,
    DisplayUnavailableError,
    net_geometry,
    signal_status,
    world_to_pixel,
)
from tsc_env.video import VideoOptions, VideoWriter, check_video_path


@pytest.fixture(scope="module")
def tiny(arterial5):
    """arterial5 with a two-cycle window (300 s) after a 60-s warm-up."""
    return dataclasses.replace(arterial5, end_s=arterial5.begin_s + 300, warmup_s=60)


def _episode(env: CycleSignalEnv, seed: int = 3):
    """Every observation, reward and info of an episode of the env's base plan, and its metrics
    (the env is closed)."""
    policy = FixedTimePolicy(env.base_plan)
    try:
        obs, infos = env.reset(seed=seed)
        out = [(obs, infos)]
        while env.agents:
            obs, rewards, _, _, infos = env.step(policy(obs))
            out.append((obs, rewards, infos))
        return out, env.episode_metrics.to_dict()
    finally:
        env.close()


def _same(a, b) -> bool:
    """Equal, bit for bit (NaN equal to NaN), through dicts, tuples, lists and arrays."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, (np.ndarray, float, np.floating)):
        return np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True) and (
            np.asarray(a).dtype == np.asarray(b).dtype)
    return a == b


# -- bad input ----------------------------------------------------------------------------------
@pytest.mark.parametrize(("kwargs", "named"), [
    ({"render_mode": "ansi"}, "render_mode='ansi'"),
    ({"render_mode": "rgb_array", "render_every_s": 0}, "render_every_s=0"),
    ({"render_mode": "rgb_array", "render_every_s": 2.5}, "render_every_s=2.5"),
    ({"render_mode": "rgb_array", "render_every_s": True}, "render_every_s=True"),
    ({"render_mode": "rgb_array", "render_width_px": 10}, "render_width_px=10"),
    ({"render_mode": "rgb_array", "render_color_by": "colour"}, "render_color_by='colour'"),
    ({"render_mode": "human", "backend": "libsumo"}, "backend='libsumo'"),
])
def test_bad_render_arguments_are_refused_before_the_scenario_is_looked_up(kwargs, named):
    """The scenario does not exist: the render argument's error comes first, so nothing was
    read or made."""
    with pytest.raises(ValueError) as err:
        CycleSignalEnv("no-such-scenario", **kwargs)
    message = str(err.value)
    assert named in message and ("valid" in message or "expected" in message)


def test_human_mode_without_a_display_names_it(monkeypatch):
    """Refused at construction (before the scenario is looked up), not by a minute of traci
    waiting for a sumo-gui that could not open its window."""
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(DisplayUnavailableError, match=r"\$DISPLAY is not set"):
        CycleSignalEnv("no-such-scenario", render_mode="human")
    monkeypatch.setenv("DISPLAY", ":54321")  # no X server there
    with pytest.raises(DisplayUnavailableError, match=r"DISPLAY=':54321'.*X54321 is missing"):
        CycleSignalEnv("no-such-scenario", render_mode="human")


def test_video_paths_are_checked_by_suffix(tmp_path):
    with pytest.raises(ValueError, match=r"--video='x\.avi'; expected a file ending in \.gif"):
        check_video_path("x.avi")
    assert check_video_path(tmp_path / "a.GIF").name == "a.GIF"
    with pytest.raises(ValueError, match="to_s=1 is before from_s=2"):
        VideoOptions(from_s=2, to_s=1)
    with pytest.raises(ValueError, match="fps=0"):
        VideoOptions(fps=0)


def _frames(n: int, size=(96, 64)) -> list[np.ndarray]:
    """``n`` different synthetic frames."""
    out = []
    for i in range(n):
        f = np.full((size[1], size[0], 3), 250, np.uint8)
        f[10:20, 5 + 5 * i: 15 + 5 * i] = SIGNAL_COLORS["G"]
        out.append(f)
    return out


def test_video_writer_png_keeps_one_frame_gif_all(tmp_path):
    png, gif = VideoWriter(tmp_path / "s.png"), VideoWriter(tmp_path / "v.gif", fps=5)
    for t, f in enumerate(_frames(3)):
        png.add(t, f)
        gif.add(t, f)
    assert png.full and png.close() == 1 and gif.close() == 3
    assert np.array_equal(np.asarray(Image.open(tmp_path / "s.png")), _frames(1)[0])
    with Image.open(tmp_path / "v.gif") as im:
        assert im.n_frames == 3 and im.info["duration"] == 200
        im.seek(2)
        assert np.array_equal(np.asarray(im.convert("RGB")), _frames(3)[2])  # exact colours
    windowed = VideoWriter(tmp_path / "w.gif", from_s=1, to_s=1)
    for t, f in enumerate(_frames(3)):
        windowed.add(t, f)
    assert windowed.close() == 1


@pytest.mark.requires("imageio_ffmpeg", "video")
def test_video_writer_mp4(tmp_path):
    with VideoWriter(tmp_path / "v.mp4", fps=4) as w:
        for t, f in enumerate(_frames(8)):
            w.add(t, f)
    assert w.n_frames == 8 and (tmp_path / "v.mp4").stat().st_size > 500
    assert [p.name for p in tmp_path.iterdir()] == ["v.mp4"]  # no temporary file left


def test_mp4_without_a_writer_names_the_package(monkeypatch):
    import tsc_env.video as video

    monkeypatch.setattr(video, "mp4_writer", lambda: None)
    with pytest.raises(ModuleNotFoundError, match=r"imageio-ffmpeg or moviepy.*tsc-rl\[video\]"):
        check_video_path("x.mp4")


# -- what a frame shows -------------------------------------------------------------------------
def test_frames_shape_timing_and_content(tiny):
    """Reset draws the first decision's frame, each step those of (t, t + C] every 5 s;
    render() is the current time's; frames are uint8 HxWx3 with vehicles and every head."""
    env = CycleSignalEnv(tiny, render_mode="rgb_array")
    try:
        env.reset(seed=1)
        first = env.render()
        assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
        assert first.shape[1] == 1280 and first.shape[0] % 16 == 0
        assert env.frame_times_s == [env.first_decision_s] and env.frames[0] is first
        t0 = env.time_s
        env.step({a: env.base_plan[a].greens_s for a in env.agents})
        assert env.frame_times_s == list(range(t0 + 5, t0 + env.cycle_s + 1, 5))
        assert env.render() is env.frames[-1]
        frame = env.frames[len(env.frames) // 2]  # mid-cycle: greens and reds
        colors = {tuple(c) for c in frame.reshape(-1, 3)}
        assert len(colors) > 20  # not blank: road, text, vehicles in several speeds, heads
        vehicle_colors = {tuple(c) for c in SPEED_LUT} & colors
        assert len(vehicle_colors) >= 3
        heads = {tuple(SIGNAL_COLORS[k]) for k in "Gr"}
        assert heads <= colors
        assert not np.array_equal(frame, first)
    finally:
        env.close()


def test_every_link_has_its_own_head_pixel(tiny):
    """Each link index of every signal gets a head on its incoming lane, and no two heads of
    the net share their centre pixel (so each pixel shows one link's state)."""
    env = CycleSignalEnv(tiny, render_mode="rgb_array")
    try:
        env.reset(seed=1)
        r = env.renderer
        geo = net_geometry(env.files.net_file)
        centres = []
        for tls in env.agents:
            n_links = len(env.base_plan[tls].phases[0].state)
            assert r.head_centres_px[tls].shape == (n_links, 2)
            assert (r.head_centres_px[tls] >= 0).all()
            assert [k for k, _ in geo.signal_links[tls]] == list(range(n_links))
            centres += [tuple(c) for c in r.head_centres_px[tls]]
        assert len(set(centres)) == len(centres)
    finally:
        env.close()


def test_heads_show_the_programs_state_every_second(tiny):
    """Frames every second of a whole cycle: at second t each head shows the state that the
    running program gives the second just simulated (t - 1), the one SUMO reports at t; the
    cycle passes through green, yellow and red."""
    env = CycleSignalEnv(tiny, render_mode="rgb_array", render_every_s=1)
    try:
        env.reset(seed=2)
        env.step({a: env.base_plan[a].greens_s for a in env.agents})
        heads = env.renderer.head_centres_px
        seen = set()
        assert len(env.frames) == env.cycle_s
        for t, frame in zip(env.frame_times_s, env.frames):
            for a in env.agents:
                prog = env.base_plan[a]
                start = env.scenario.begin_s + prog.offset_s
                phase = bisect.bisect_right(prog.phase_ends_s, (t - 1 - start) % prog.cycle_s)
                state = prog.phases[phase].state
                for k, (col, row) in enumerate(heads[a]):
                    assert tuple(frame[row, col]) == SIGNAL_COLORS[state[k]], (t, a, k, state)
                seen |= set(state)
                # the panel's green is the one the heads show (-1 in a change interval)
                status = signal_status(a, start, prog, t)
                assert (status.green >= 0) == is_green_state(state)
                if status.green >= 0:
                    assert prog.phases[prog.green_indices[status.green]].state == state
                assert status.second_in_cycle_s == (t - 1 - start) % prog.cycle_s + 1
        assert {"G", "y", "r"} <= seen
    finally:
        env.close()


def test_vehicles_are_drawn_where_sumo_has_them(tiny):
    """At the step's end (the last frame), SUMO's own positions through the documented
    transform land on pixels of each vehicle's speed colour (vehicles away from others and from
    the heads, so no other drawing covers them)."""
    env = CycleSignalEnv(tiny, render_mode="rgb_array")
    try:
        env.reset(seed=4)
        env.step({a: env.base_plan[a].greens_s for a in env.agents})
        frame, r = env.render(), env.renderer
        conn = env.simulation.conn
        ids = conn.vehicle.getIDList()
        xy = np.array([conn.vehicle.getPosition(v) for v in ids])
        speed = np.array([conn.vehicle.getSpeed(v) for v in ids])
        px = world_to_pixel(r.view, xy)
        assert np.allclose(px[0], r.view.to_pixel(*xy[0]))
        heads = np.concatenate(list(r.head_centres_px.values()))
        colors = r.vehicle_colors(speed)
        checked = 0
        for i, (p, want) in enumerate(zip(px, colors)):
            others = np.delete(px, i, axis=0)
            if (np.hypot(*(others - p).T).min(initial=1e9) < 10
                    or np.hypot(*(heads - p).T).min() < 6):
                continue
            row, col = r.view.pixel(*xy[i])
            assert (row, col) == (round(p[1]), round(p[0]))
            assert tuple(frame[row, col]) == tuple(want), ids[i]
            checked += 1
        assert checked >= 5
        # the net's bounding box maps onto the map area's margins
        (x0, y0), (x1, y1) = net_geometry(env.files.net_file).bbox_m
        c0, r1 = r.view.to_pixel(x0, y0)
        c1, r0 = r.view.to_pixel(x1, y1)
        assert (c0, r0) == (r.view.left_px, r.view.top_px)
        assert r0 < r1 < r.height_px  # the whole net above the panel
        assert abs(c1 - (r.width_px - r.view.left_px)) < 1e-6
    finally:
        env.close()


def test_rendering_changes_nothing_and_costs_nothing_when_off(tiny, monkeypatch):
    """The same episode with frames every 7 s (a grid that misses the step ends, which
    render() then draws) gives every observation, reward, info and metric of the episode
    without them, bit for bit; without rendering nothing is read for frames."""
    import tsc_env.render as render

    def refuse(*_, **__):
        raise AssertionError("a frame was read with render_mode=None")

    with monkeypatch.context() as m:
        m.setattr(render, "read_vehicles", refuse)
        m.setattr(render, "read_signal_states", refuse)
        m.setattr(CycleSignalEnv, "_next_frame_s", refuse)
        plain = CycleSignalEnv(tiny)
        off, off_metrics = _episode(plain)
        assert plain.frames == [] and plain.renderer is None

    env = CycleSignalEnv(tiny, render_mode="rgb_array", render_every_s=7)
    t0 = env.first_decision_s
    env.reset(seed=3)
    env.step({a: env.base_plan[a].greens_s for a in env.agents})
    assert env.frame_times_s == list(range(t0 + 7, t0 + env.cycle_s, 7))
    assert env.render().shape == env.frames[-1].shape
    assert not np.array_equal(env.render(), env.frames[-1])  # 150 s: not on the 7-s grid
    on, on_metrics = _episode(env)
    assert _same(off, on)
    assert _same(off_metrics, on_metrics)


# -- sumo-gui -----------------------------------------------------------------------------------
@pytest.fixture
def x_display(monkeypatch):
    """An X display: ``$DISPLAY`` if set, else a private Xvfb started (and stopped) here."""
    if os.environ.get("DISPLAY"):
        yield os.environ["DISPLAY"]
        return
    if shutil.which("Xvfb") is None:
        pytest.skip("no X display: $DISPLAY is unset and Xvfb is not installed "
                    "(apt-get install xvfb)")
    read, write = os.pipe()
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x800x24",
                             "-nolisten", "tcp"], pass_fds=(write,),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as fh:
        number = fh.readline().strip()
    try:
        if not number:
            pytest.skip("Xvfb is installed but did not start a display")
        monkeypatch.setenv("DISPLAY", f":{number}")
        yield f":{number}"
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_human_mode_runs_sumo_gui_with_the_same_numbers(tiny, x_display, tmp_path):
    """sumo-gui through traci: a screenshot of its view, and the episode's numbers equal to
    the headless run's, bit for bit."""
    env = CycleSignalEnv(tiny, render_mode="human")
    assert env.backend == "traci"
    shot = tmp_path / "gui.png"
    policy = FixedTimePolicy(env.base_plan)
    try:
        obs, _ = env.reset(seed=3)
        assert env.backend_used == "traci" and env.render() is None
        gui = env.simulation.conn.gui
        gui.screenshot(gui.getIDList()[0], str(shot), 400, 240)
        steps = [(obs,)]
        while env.agents:
            obs, rewards, _, _, infos = env.step(policy(obs))
            steps.append((obs, rewards, infos))
        metrics = env.episode_metrics.to_dict()
    finally:
        env.close()
    img = np.asarray(Image.open(shot).convert("RGB"))
    dark = (img.max(axis=2) < 100).mean()  # the roads on sumo-gui's white ground
    assert img.shape == (240, 400, 3) and 0.002 < dark < 0.5
    headless, headless_metrics = _episode(CycleSignalEnv(tiny, backend="traci"))
    assert _same([s[0] for s in steps], [s[0] for s in headless])
    assert _same(metrics, headless_metrics)


# -- Gymnasium ------------------------------------------------------------------------------
@pytest.mark.requires("moviepy", "video")  # RecordVideo writes with moviepy
def test_gym_env_renders_and_record_video_writes_a_file(tmp_path):
    import gymnasium
    from gymnasium.wrappers import RecordVideo

    import tsc_env  # noqa: F401  (registers the ids)

    env = gymnasium.make("tsc/SynthGrid1x1-v0", scenario="grid:1x1:duration=400",
                         warmup_s=60, render_mode="rgb_array", render_width_px=320)
    assert env.unwrapped.render_mode == "rgb_array"
    env = RecordVideo(env, str(tmp_path / "videos"), disable_logger=True)
    try:
        env.reset(seed=0)
        frame = env.render()
        assert frame.dtype == np.uint8 and frame.shape[1] == 320
        steps, truncated = 0, False
        while not truncated:
            _, _, _, truncated, _ = env.step(env.action_space.sample())
            steps += 1
        assert len(env.unwrapped.frames) > 1
    finally:
        env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000
    assert steps >= 3


# -- the CLI --------------------------------------------------------------------------------
def test_tsc_evaluate_video_writes_a_gif_of_the_first_seed(tmp_path, capsys,
                                                           short_arterial5_cfg):
    from tsc_algos.cli import main

    gif = tmp_path / "a5.gif"
    scenario = f"{short_arterial5_cfg}:end=63300"
    assert main(["evaluate", "--scenario", scenario, "--seeds", "5", "--json", "--workers",
                 "1", "--video", str(gif), "--video-every-s", "10", "--video-width-px",
                 "480"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["video"] == {"path": str(gif), "frames": 31, "seed": 5}
    with Image.open(gif) as im:
        assert im.n_frames == 31 and im.size[0] == 480 and im.info["duration"] == 100
        im.seek(15)
        assert len(im.convert("RGB").getcolors(1 << 16)) > 10
    assert main(["evaluate", "--scenario", scenario, "--seeds", "5", "--video",
                 str(tmp_path / "a5.avi")]) == 2
    assert "--video=" in capsys.readouterr().err


def test_bench_videos_one_per_controller(tmp_path, short_arterial5_cfg):
    """One video per (scenario, controller), named after both; actuated (SUMO's own control)
    has no frames and is said to be skipped; a still stops the episode at its frame."""
    from tsc_env.bench import record_bench_videos, video_name

    scenario = f"{short_arterial5_cfg}:end=63300"
    rows = record_bench_videos([scenario], ["current", "random", "actuated"], 0, tmp_path,
                               options=VideoOptions(width_px=320, to_s=63100), workers=2)
    assert [r["controller"] for r in rows] == ["current", "random", "actuated"]
    assert "outside the env" in rows[2]["skipped"]
    for row in rows[:2]:
        assert row["path"] == str(tmp_path / video_name("arterial5_short", row["controller"],
                                                        "gif"))
        assert row["frames"] == 21  # 63000 .. 63100 every 5 s
        with Image.open(row["path"]) as im:
            assert im.n_frames == 21
    last = []
    for row in rows[:2]:
        with Image.open(row["path"]) as im:
            im.seek(20)
            last.append(np.asarray(im.convert("RGB")))
    assert last[0].shape == last[1].shape and not np.array_equal(*last)
