"""Rendering a SUMO run: frames drawn from the net's geometry and the simulation's state.

Two render modes (``CycleSignalEnv(render_mode=...)``; docs/render.md):

- ``"rgb_array"``: :class:`NetRenderer` draws headless frames with Pillow. The static picture
  (junction shapes and lanes, sumolib's geometry, read once per net file and cached with the
  picture itself) is made once; each frame copies it and draws only what moves: the vehicles
  (``vehicle.getPosition``, ``getAngle``, ``getLength`` and their speed or waiting time), each
  signal head in its current colour (``trafficlight.getRedYellowGreenState``: link index ``i`` of
  the state string is drawn on the incoming lane of link ``i``, next to its stop line), the clock,
  and each intersection's current green and second of its cycle.
- ``"human"``: sumo-gui of the same SUMO install, driven through traci
  (:class:`GuiSimulationConfig`), on the X display ``$DISPLAY`` (:func:`check_display`).

The world -> pixel transform is :class:`ViewTransform` (:func:`world_to_pixel` for arrays): SUMO's
x (east, metres) grows to the right, y (north) upwards; a point is drawn on the pixel
``frame[row, col]`` with ``(row, col) = view.pixel(x_m, y_m)``.

Costs: nothing when rendering is off (the env neither builds a renderer nor reads anything
more). Per frame: one read per vehicle and variable (five getters) and one state read per signal,
which change nothing in SUMO, so the run is the same, bit for bit, with or without frames.
"""

from __future__ import annotations

import bisect
import dataclasses
import os
import re
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from tsc_env.network import read_net
from tsc_env.plan import IntersectionProgram
from tsc_env.simulation import SimulationConfig, fast_getter, sumo_binary

RENDER_MODES = ("rgb_array", "human")
"""``render_mode=``: ``"rgb_array"`` (headless frames, :class:`NetRenderer`), ``"human"``
(sumo-gui on ``$DISPLAY``), or ``None`` (the default: nothing is drawn, nothing more is read)."""

COLOR_BY = ("speed", "waiting")
"""``render_color_by=``: vehicles coloured by speed (:data:`SPEED_LUT`: dark blue halted ->
light blue at the net's highest speed limit) or by waiting (:data:`WAITING_LUT`: light blue
0 s -> purple -> dark red at :data:`WAITING_REF_S` halted in a row)."""

DEFAULT_RENDER_EVERY_S = 5
"""Seconds between frames within a cycle (the env's default sampling step, so a 150-s cycle
gives 30 frames)."""

DEFAULT_WIDTH_PX = 1280
"""Frame width in pixels (the height follows the net's aspect, plus the header and panel)."""

WIDTH_RANGE_PX = (160, 7680)
"""The frame widths accepted (pixels)."""

WAITING_REF_S = 60.0
"""Waiting time (s, halted in a row) drawn fully red with ``render_color_by="waiting"``."""

SIGNAL_COLORS: Mapping[str, tuple[int, int, int]] = {
    "G": (0, 230, 0),  # green, priority
    "g": (0, 150, 0),  # green, must yield
    "y": (255, 255, 0),  # yellow
    "Y": (255, 255, 0),
    "r": (255, 0, 0),  # red
    "u": (255, 128, 0),  # red-yellow
    "o": (128, 64, 0),  # off, blinking
    "O": (0, 255, 255),  # off, no signal
    "s": (128, 0, 128),  # stop sign
}
"""The colour of each SUMO signal state letter (sumo-gui's palette)."""

BACKGROUND = (250, 250, 247)
JUNCTION = (185, 185, 190)
LANE = (165, 165, 170)
TEXT = (30, 30, 35)
_SPEED_STOPS = ((0.0, (15, 15, 100)), (0.5, (60, 90, 200)), (1.0, (110, 200, 255)))
"""Vehicles in blues (dark halted, light at the speed limit), so that the only reds, yellows
and greens of a frame are the signal heads'."""
_WAITING_STOPS = ((0.0, (110, 200, 255)), (0.5, (150, 60, 190)), (1.0, (110, 0, 60)))
_LUT_SIZE = 64
_HEADER_PX = 24
_ROW_PX = 18
_MARGIN_PX = 16


def _ramp(stops: Sequence[tuple[float, tuple[int, int, int]]], n: int) -> np.ndarray:
    """[n, 3] uint8 colours interpolated linearly between ``stops`` (position in [0, 1])."""
    pos = np.linspace(0.0, 1.0, n)
    xs = [p for p, _ in stops]
    return np.stack([np.interp(pos, xs, [c[i] for _, c in stops]) for i in range(3)],
                    axis=1).round().astype(np.uint8)


SPEED_LUT = _ramp(_SPEED_STOPS, _LUT_SIZE)
"""Vehicle colours by speed: halted (index 0, dark blue) to the net's highest speed limit (last,
light blue)."""
WAITING_LUT = _ramp(_WAITING_STOPS, _LUT_SIZE)
"""Vehicle colours by waiting: none (index 0, light blue) through purple to
:data:`WAITING_REF_S` or more halted in a row (dark red)."""


def check_render_mode(render_mode: object) -> str | None:
    """``render_mode`` if it is ``None`` or one of :data:`RENDER_MODES`, else ``ValueError``."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode={render_mode!r}; valid: None (no rendering), "
                         "'rgb_array' (headless frames as HxWx3 uint8 arrays), 'human' (sumo-gui "
                         "on the X display $DISPLAY)")
    return render_mode


def check_render_every_s(render_every_s: object, name: str = "render_every_s") -> int:
    """The frame interval as an int: a whole number of seconds >= 1, else ``ValueError``."""
    ok = (isinstance(render_every_s, (int, np.integer)) and not isinstance(render_every_s, bool)
          and render_every_s >= 1)
    if not ok:
        raise ValueError(f"{name}={render_every_s!r}; expected a whole number of "
                         "seconds >= 1 (the simulation time between two frames)")
    return int(render_every_s)


def check_width_px(width_px: object, name: str = "render_width_px") -> int:
    """The frame width as an int within :data:`WIDTH_RANGE_PX`, else ``ValueError``."""
    lo, hi = WIDTH_RANGE_PX
    ok = isinstance(width_px, (int, np.integer)) and not isinstance(width_px, bool)
    if not ok or not lo <= width_px <= hi:
        raise ValueError(f"{name}={width_px!r}; expected a whole number of pixels in "
                         f"[{lo}, {hi}] (rounded up to a multiple of 16 for video codecs)")
    return int(width_px)


def check_color_by(color_by: object) -> str:
    """``color_by`` if it is one of :data:`COLOR_BY`, else ``ValueError``."""
    if color_by not in COLOR_BY:
        raise ValueError(f"render_color_by={color_by!r}; valid: 'speed' (dark blue halted -> "
                         "light blue at the speed limit), 'waiting' (light blue -> dark red at "
                         f"{WAITING_REF_S:.0f} s halted in a row)")
    return color_by


# -- the world -> pixel transform ---------------------------------------------------------------
@dataclass(frozen=True)
class ViewTransform:
    """SUMO's plane (metres; x east, y north) -> a frame's pixels (column right, row down).

    ``col = left_px + (x_m - x_min_m) * px_per_m``, ``row = top_px + (y_max_m - y_m) *
    px_per_m``; a point lies on the pixel ``(round(row), round(col))``."""

    x_min_m: float
    y_max_m: float
    px_per_m: float
    left_px: float
    top_px: float

    def to_pixel(self, x_m: float, y_m: float) -> tuple[float, float]:
        """``(col, row)`` of a point, as floats (Pillow's drawing coordinates)."""
        col, row = world_to_pixel(self, np.array([[x_m, y_m]]))[0]
        return float(col), float(row)

    def pixel(self, x_m: float, y_m: float) -> tuple[int, int]:
        """``(row, col)``: the index of the pixel a point is drawn on (``frame[row, col]``)."""
        col, row = self.to_pixel(x_m, y_m)
        return round(row), round(col)


def world_to_pixel(view: ViewTransform, xy_m: np.ndarray) -> np.ndarray:
    """[N, 2] points (x, y metres) -> [N, 2] float (col, row) pixel coordinates (see
    :class:`ViewTransform`)."""
    xy = np.asarray(xy_m, np.float64).reshape(-1, 2)
    return np.stack([view.left_px + (xy[:, 0] - view.x_min_m) * view.px_per_m,
                     view.top_px + (view.y_max_m - xy[:, 1]) * view.px_per_m], axis=1)


def codec_size_px(size_px: int) -> int:
    """``size_px`` rounded up to a multiple of 16 (what video codecs take), for a frame's width
    or height."""
    return -(-int(size_px) // 16) * 16


def fit_view(bbox_m: tuple[tuple[float, float], tuple[float, float]], width_px: int,
             ) -> tuple[ViewTransform, int]:
    """The transform that fits ``bbox_m`` ((x_min, y_min), (x_max, y_max)) into a frame of
    ``width_px`` (rounded up to a multiple of 16), below the header; and the map's height."""
    (x0, y0), (x1, y1) = bbox_m
    width = codec_size_px(width_px)
    span_x, span_y = max(x1 - x0, 1.0), max(y1 - y0, 1.0)
    scale = (width - 2 * _MARGIN_PX) / span_x
    map_h = int(np.ceil(span_y * scale)) + 2 * _MARGIN_PX
    return ViewTransform(x0, y1, scale, _MARGIN_PX, _HEADER_PX + _MARGIN_PX), map_h


# -- the net's static geometry (read once per file) ------------------------------------------
@dataclass(frozen=True)
class NetGeometry:
    """What is drawn of a net, from sumolib: lane polylines and widths (metres), junction
    polygons, each signal's links (link index -> incoming lane) and its junction's centre."""

    bbox_m: tuple[tuple[float, float], tuple[float, float]]
    lanes: tuple[tuple[np.ndarray, float], ...]
    """(polyline [K, 2] metres, width metres) of every lane of every non-internal edge."""
    lane_shapes: Mapping[str, np.ndarray]
    junctions: tuple[np.ndarray, ...]
    signal_links: Mapping[str, tuple[tuple[int, str], ...]]
    """tls id -> (link index, incoming lane id), sorted by index (sumolib's connections: what
    ``trafficlight.getControlledLinks`` reports)."""
    signal_centres_m: Mapping[str, tuple[float, float]]
    lane_widths_m: Mapping[str, float]
    max_speed_mps: float


@lru_cache(maxsize=8)
def _geometry(path: str, mtime: float) -> NetGeometry:
    net = read_net(path)
    lanes, shapes, widths, speeds = [], {}, {}, []
    for edge in net.getEdges(withInternal=False):
        for lane in edge.getLanes():
            shape = np.asarray(lane.getShape(), np.float64)
            lanes.append((shape, float(lane.getWidth())))
            shapes[lane.getID()] = shape
            widths[lane.getID()] = float(lane.getWidth())
            speeds.append(float(lane.getSpeed()))
    junctions = tuple(np.asarray(n.getShape(), np.float64) for n in net.getNodes()
                      if len(n.getShape()) >= 3)
    links, centres = {}, {}
    for tls in net.getTrafficLights():
        if not tls.getPrograms():
            continue
        conns = sorted({(int(k), i.getID()) for i, _, k in tls.getConnections()})
        links[tls.getID()] = tuple(conns)
        nodes = {i.getEdge().getToNode() for i, _, _ in tls.getConnections()}
        centres[tls.getID()] = tuple(np.mean([n.getCoord()[:2] for n in nodes], axis=0))
    (x0, y0), (x1, y1) = net.getBBoxXY()
    return NetGeometry(((x0, y0), (x1, y1)), tuple(lanes), shapes, junctions, links, centres,
                       widths, max(speeds) if speeds else 13.89)


def net_geometry(net_file: str | os.PathLike) -> NetGeometry:
    """The net's :class:`NetGeometry`, read once per file and modification time."""
    path = os.fspath(net_file)
    return _geometry(path, os.path.getmtime(path))


# -- what moves: read from the simulation ------------------------------------------------------
@dataclass(frozen=True)
class VehicleSnapshot:
    """Every vehicle in the network at one instant."""

    ids: tuple[str, ...]
    xy_m: np.ndarray
    """[N, 2] front bumper positions (``vehicle.getPosition``), metres."""
    angle_deg: np.ndarray
    """[N] headings, degrees clockwise from north (``vehicle.getAngle``)."""
    length_m: np.ndarray
    value: np.ndarray
    """[N] what colours them: speed (m/s) or waiting (s), by the renderer's ``color_by``."""


@dataclass(frozen=True)
class SignalStatus:
    """An intersection's signal at a frame's instant, for the panel."""

    tls_id: str
    green: int
    """Which green (0-based) runs, -1 during a transition."""
    n_greens: int
    second_in_cycle_s: int
    """Seconds of the running cycle simulated so far, 1..cycle_s."""
    cycle_s: int


def signal_status(tls_id: str, cycle_start_s: int, program: IntersectionProgram,
                  time_s: int) -> SignalStatus:
    """The status shown at ``time_s``: that of the second just simulated (``time_s - 1``), the
    one SUMO's state reports at ``time_s`` (a phase switching at T is reported from T + 1 on),
    of ``program`` whose cycles start at ``cycle_start_s + k C``."""
    pos = (time_s - 1 - cycle_start_s) % program.cycle_s
    phase = bisect.bisect_right(program.phase_ends_s, pos)
    greens = program.green_indices
    green = greens.index(phase) if phase in greens else -1
    return SignalStatus(tls_id, green, len(greens), int(pos) + 1, int(program.cycle_s))


def read_vehicles(conn, color_by: str = "speed") -> VehicleSnapshot:
    """Every vehicle's position, heading, length and speed (or waiting) now, from a libsumo or
    traci connection; reads only, SUMO's state is unchanged."""
    ids = tuple(conn.vehicle.getIDList())
    n = len(ids)
    pos = fast_getter(conn, "vehicle", "getPosition")
    xy = np.array([pos(v) for v in ids], np.float64).reshape(n, 2)
    angle = np.fromiter(map(fast_getter(conn, "vehicle", "getAngle"), ids), np.float64, n)
    length = np.fromiter(map(fast_getter(conn, "vehicle", "getLength"), ids), np.float64, n)
    name = "getSpeed" if color_by == "speed" else "getWaitingTime"
    value = np.fromiter(map(fast_getter(conn, "vehicle", name), ids), np.float64, n)
    return VehicleSnapshot(ids, xy, angle, length, value)


def read_signal_states(conn, tls_ids: Sequence[str]) -> dict[str, str]:
    """Each signal's state string now (``trafficlight.getRedYellowGreenState``)."""
    get = fast_getter(conn, "trafficlight", "getRedYellowGreenState")
    return {t: get(t) for t in tls_ids}


def read_frame_state(sim, color_by: str, tls_ids: Sequence[str]
                     ) -> tuple[VehicleSnapshot, dict[str, str]]:
    """What a frame of run ``sim`` shows now: its vehicles and ``tls_ids``' signal states. A run
    in a child process (:class:`~tsc_env.sim_process.ProcessSimulation`) reads both there, in one
    message; any other through its ``conn``."""
    in_child = getattr(sim, "snapshot", None)
    if in_child is not None:
        return in_child(color_by, tls_ids)
    return read_vehicles(sim.conn, color_by), read_signal_states(sim.conn, tls_ids)


# -- drawing ------------------------------------------------------------------------------------
def _font(size_px: int) -> ImageFont.ImageFont:
    try:
        return ImageFont.load_default(size=size_px)
    except (TypeError, OSError):  # Pillow without FreeType: the fixed bitmap font
        return ImageFont.load_default()


class NetRenderer:
    """Frames of one net: the static picture made once, vehicles and signals drawn per frame.

    ``tls_ids``: the signals whose heads are drawn (default: every signal of the net with a
    program); ``panel_ids``: those listed in the panel with their green and cycle second
    (default: ``tls_ids``). ``color_by``: ``"speed"`` or ``"waiting"`` (:data:`COLOR_BY`)."""

    def __init__(self, net_file: str | os.PathLike, *, tls_ids: Sequence[str] | None = None,
                 panel_ids: Sequence[str] | None = None, width_px: int = DEFAULT_WIDTH_PX,
                 color_by: str = "speed"):
        self.geometry = geo = net_geometry(net_file)
        self.net_file = os.fspath(net_file)
        self.color_by = check_color_by(color_by)
        self.tls_ids = tuple(geo.signal_links) if tls_ids is None else tuple(tls_ids)
        unknown = [t for t in self.tls_ids if t not in geo.signal_links]
        if unknown:
            raise ValueError(f"signals {unknown} are not in the net {self.net_file}")
        self.panel_ids = self.tls_ids if panel_ids is None else tuple(panel_ids)
        self.view, map_h = fit_view(geo.bbox_m, check_width_px(width_px, "width_px"))
        self.width_px = codec_size_px(width_px)
        self._font = _font(13)
        self._masks: dict[str, tuple[Image.Image, float]] = {}
        self._panel_cols = max(1, self.width_px // 230)
        rows = -(-len(self.panel_ids) // self._panel_cols)
        self._map_bottom_px = _HEADER_PX + map_h
        self.height_px = codec_size_px(self._map_bottom_px + rows * _ROW_PX + 6)
        lane_px = min(geo.lane_widths_m.values(), default=3.2) * self.view.px_per_m
        self.head_half_px = int(min(6, max(1, round(lane_px / 2))))
        """Half the side of a head's square, pixels (the head is ``2 h + 1`` pixels wide)."""
        self.head_centres_px = self._place_heads()
        self._background = self._draw_background()

    # -- static ---------------------------------------------------------------------------------
    def _place_heads(self) -> dict[str, np.ndarray]:
        """tls -> [n_links, 2] integer (col, row) centres of each link's head, indexed by link
        index (-1 where an index has no link): on the incoming lane's centre line, the first
        link of a lane next to its stop line and the others behind it, one head apart."""
        geo, h = self.geometry, self.head_half_px
        out = {}
        for tls in self.tls_ids:
            links = geo.signal_links[tls]
            n = max(k for k, _ in links) + 1 if links else 0
            centres = np.full((n, 2), -1, np.int64)
            rank: dict[str, int] = {}
            for k, lane in links:
                shape = world_to_pixel(self.view, geo.lane_shapes[lane])
                end, prev = shape[-1], shape[-2]
                u = end - prev
                u = u / (np.hypot(*u) or 1.0)
                j = rank.get(lane, 0)
                rank[lane] = j + 1
                centres[k] = np.round(end - u * ((j + 0.5) * (2 * h + 1))).astype(np.int64)
            out[tls] = centres
        return out

    def _draw_background(self) -> Image.Image:
        geo, view = self.geometry, self.view
        img = Image.new("RGB", (self.width_px, self.height_px), BACKGROUND)
        draw = ImageDraw.Draw(img)
        for poly in geo.junctions:
            draw.polygon([tuple(p) for p in world_to_pixel(view, poly)], fill=JUNCTION)
        for shape, width_m in geo.lanes:
            pts = [tuple(p) for p in world_to_pixel(view, shape)]
            draw.line(pts, fill=LANE, width=max(1, int(np.ceil(width_m * view.px_per_m))),
                      joint="curve")
        for tls in self.tls_ids:
            col, row = view.to_pixel(*geo.signal_centres_m[tls])
            draw.text((col + 10, row - 26), tls, fill=TEXT, font=self._font)
        draw.line([(0, self._map_bottom_px), (self.width_px, self._map_bottom_px)],
                  fill=JUNCTION, width=1)
        return img

    # -- per frame ------------------------------------------------------------------------------
    def vehicle_colors(self, value: np.ndarray) -> np.ndarray:
        """[N, 3] uint8 colour of each vehicle from its speed (m/s) or waiting (s)."""
        if self.color_by == "speed":
            frac, lut = np.asarray(value) / self.geometry.max_speed_mps, SPEED_LUT
            idx = np.where(np.asarray(value) < 0.1, 0,
                           np.clip(np.ceil(frac * (_LUT_SIZE - 1)), 1, _LUT_SIZE - 1))
        else:
            frac, lut = np.asarray(value) / WAITING_REF_S, WAITING_LUT
            idx = np.clip(np.round(frac * (_LUT_SIZE - 1)), 0, _LUT_SIZE - 1)
        return lut[idx.astype(np.int64)]

    def draw(self, time_s: int, vehicles: VehicleSnapshot, states: Mapping[str, str],
             statuses: Sequence[SignalStatus] = (), title: str = "") -> np.ndarray:
        """One frame, [H, W, 3] uint8: the background, the vehicles (front to rear along their
        heading), the signal heads in ``states``' colours (on top), the header (``title``, the
        clock) and the panel (``statuses``)."""
        img = self._background.copy()
        draw = ImageDraw.Draw(img)
        view = self.view
        width = max(2, round(2.0 * view.px_per_m))
        front = world_to_pixel(view, vehicles.xy_m)
        rad = np.radians(vehicles.angle_deg)
        back_xy = vehicles.xy_m - vehicles.length_m[:, None] * np.stack(
            [np.sin(rad), np.cos(rad)], axis=1)
        rear = world_to_pixel(view, back_xy)
        for f, r, c in zip(front, rear, self.vehicle_colors(vehicles.value)):
            color = tuple(int(v) for v in c)
            draw.line([tuple(f), tuple(r)], fill=color, width=width)
            draw.point((round(f[0]), round(f[1])), fill=color)
        h = self.head_half_px
        for tls in self.tls_ids:
            state = states.get(tls)
            if state is None:
                continue
            for k, (col, row) in enumerate(self.head_centres_px[tls]):
                if col < 0 or k >= len(state):
                    continue
                draw.rectangle([col - h, row - h, col + h, row + h],
                               fill=SIGNAL_COLORS.get(state[k], (0, 0, 0)))
        self._draw_text(img, time_s, statuses, title)
        return np.asarray(img, dtype=np.uint8)

    def _text(self, img: Image.Image, xy: tuple[float, float], text: str,
              color: tuple[int, int, int]) -> float:
        """Paste ``text`` at ``xy`` (its mask rendered once per text); return its width with
        two spaces after it (where the next text goes)."""
        mask, width = self._mask(text)
        img.paste(color, (round(xy[0]), round(xy[1])), mask)
        return width

    def _mask(self, text: str) -> tuple[Image.Image, float]:
        """The text's mask and advance, from this renderer's cache (a panel repeats a few
        hundred texts: seconds of the cycle, greens; each clock text is new, so the cache is
        emptied when it grows past 4096)."""
        hit = self._masks.get(text)
        if hit is None:
            _, _, right, bottom = self._font.getbbox(text)
            mask = Image.new("L", (max(1, int(right) + 1), max(1, int(bottom) + 1)), 0)
            ImageDraw.Draw(mask).text((0, 0), text, fill=255, font=self._font)
            if len(self._masks) >= 4096:
                self._masks.clear()
            hit = self._masks[text] = (mask, float(self._font.getlength(text + "  ")))
        return hit

    def _draw_text(self, img: Image.Image, time_s: int, statuses: Sequence[SignalStatus],
                   title: str) -> None:
        t = int(time_s)
        clock = f"{t // 3600 % 24:02d}:{t // 60 % 60:02d}:{t % 60:02d}  (t = {t} s)"
        self._text(img, (_MARGIN_PX, 5), title, TEXT)
        right = self._font.getlength(clock)
        self._text(img, (self.width_px - _MARGIN_PX - right, 5), clock, TEXT)
        col_w = self.width_px // self._panel_cols
        for i, s in enumerate(statuses):
            x = _MARGIN_PX // 2 + (i % self._panel_cols) * col_w
            y = self._map_bottom_px + 4 + (i // self._panel_cols) * _ROW_PX
            what = f"green {s.green + 1}/{s.n_greens}" if s.green >= 0 else "change"
            color = (0, 120, 0) if s.green >= 0 else (170, 110, 0)
            x += self._text(img, (x, y), s.tls_id, TEXT)
            x += self._text(img, (x, y), what, color)
            self._text(img, (x, y), f"{s.second_in_cycle_s}/{s.cycle_s} s", TEXT)

    def frame(self, conn, time_s: int, statuses: Sequence[SignalStatus] = (),
              title: str = "") -> np.ndarray:
        """:meth:`draw` of what ``conn`` (libsumo or traci) reports now."""
        return self.draw(time_s, read_vehicles(conn, self.color_by),
                         read_signal_states(conn, self.tls_ids), statuses, title)


@lru_cache(maxsize=8)
def _cached_renderer(path: str, mtime: float, panel_ids: tuple[str, ...], width_px: int,
                     color_by: str) -> NetRenderer:
    return NetRenderer(path, panel_ids=panel_ids, width_px=width_px, color_by=color_by)


def net_renderer(net_file: str | os.PathLike, panel_ids: tuple[str, ...],
                 width_px: int = DEFAULT_WIDTH_PX, color_by: str = "speed") -> NetRenderer:
    """A :class:`NetRenderer` of every signal of the net, shared by the envs of this process
    that draw the same net the same way (its background is drawn once)."""
    path = os.fspath(net_file)
    return _cached_renderer(path, os.path.getmtime(path), tuple(panel_ids), int(width_px),
                            color_by)


# -- render_mode="human": sumo-gui ------------------------------------------------------------
class DisplayUnavailableError(RuntimeError):
    """``render_mode="human"`` needs an X display (``$DISPLAY``) and there is none."""


GUI_ARGS = ("--start", "--quit-on-end")
"""sumo-gui's options in human mode: run as soon as traci steps it, close with the run."""


def check_display() -> str:
    """The X display sumo-gui will open (``$DISPLAY``) and the sumo-gui binary, or
    :class:`DisplayUnavailableError` / ``FileNotFoundError`` saying what is missing."""
    display = os.environ.get("DISPLAY", "")
    if not display:
        hint = (" (Xvfb is installed: run under `xvfb-run -a ...` for a virtual one)"
                if shutil.which("Xvfb") else "")
        raise DisplayUnavailableError(
            "render_mode='human' opens sumo-gui, which needs an X display, and $DISPLAY is not "
            f"set{hint}; use render_mode='rgb_array' for headless frames")
    local = re.fullmatch(r"(?:unix)?:(\d+)(?:\.\d+)?", display)
    if local and not os.path.exists(f"/tmp/.X11-unix/X{local.group(1)}"):
        # sumo-gui would exit at once and traci wait a minute for it to listen
        raise DisplayUnavailableError(
            f"render_mode='human' opens sumo-gui on $DISPLAY={display!r}, and no X server "
            f"listens there (/tmp/.X11-unix/X{local.group(1)} is missing); start one (e.g. "
            "`Xvfb :99 &` then DISPLAY=:99) or use render_mode='rgb_array'")
    sumo_binary("sumo-gui")  # FileNotFoundError naming it when SUMO has no GUI build
    return display


@dataclass(frozen=True)
class GuiSimulationConfig(SimulationConfig):
    """A :class:`~tsc_env.simulation.SimulationConfig` whose command runs sumo-gui (same SUMO,
    same options, plus :data:`GUI_ARGS`); run it with ``backend="traci"``."""

    gui_args: tuple[str, ...] = GUI_ARGS

    def command(self, binary: str = "sumo") -> list[str]:
        return [sumo_binary("sumo-gui"), *super().command(binary)[1:], *self.gui_args]

    @classmethod
    def of(cls, config: SimulationConfig) -> GuiSimulationConfig:
        """``config`` run in sumo-gui, through traci."""
        fields = {f.name: getattr(config, f.name) for f in dataclasses.fields(config)}
        return cls(**{**fields, "backend": "traci"})
