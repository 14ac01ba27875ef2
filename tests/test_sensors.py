"""tsc_env.sensors: what an agent's observation holds when its camera is up or down, on hand-made
readings (no simulator), with exact expectations; and the env's use of it."""

from __future__ import annotations

import numpy as np
import pytest

from tsc_env.faults import FaultModel, RandomOutages
from tsc_env.observations import (
    AgentSpec,
    DefaultObservation,
    LaneLayout,
    PressureObservation,
    QueueObservation,
    Reading,
    ReadingBatch,
)
from tsc_env.sensors import FAULT_FILLS, Sensors

INF = np.inf
F32 = np.float32

SPEC = AgentSpec(
    "J1", ("in_0", "in_1"), np.array([10.0, 20.0], F32), 2,
    np.array([5.0, 5.0], F32), np.array([60.0, 60.0], F32), ("out_0",),
    (((0, 0),), ((1, 0),)))
DOWN = FaultModel.schedule([("J1", 100, 200)])
"""J1's camera is down for 100 <= t < 200 s."""
UP_S, DOWN_S = 50, 150


def reading_a() -> Reading:
    """Camera data (queue, vehicles, speed, waiting) -> lanes [2, 3, 4, 6, .5, .5, 2, 2]."""
    return Reading(np.array([2.0, 3.0], F32), np.array([4.0, 6.0], F32),
                   np.array([5.0, 10.0], F32), np.array([8.0, 12.0], F32),
                   np.array([30.0, 40.0], F32), 80.0, 0.25,
                   out_vehicles=np.array([7.0], F32))


def reading_b() -> Reading:
    """Other camera data -> lanes [1, 0, 1, 2, 1, 1.5, 3, 2]; greens / C [.25, .625]; t .5."""
    return Reading(np.array([1.0, 0.0], F32), np.array([1.0, 2.0], F32),
                   np.array([10.0, 30.0], F32), np.array([3.0, 4.0], F32),
                   np.array([20.0, 50.0], F32), 80.0, 0.5,
                   out_vehicles=np.array([1.0], F32))


LANES_A = [2, 3, 4, 6, 0.5, 0.5, 2, 2]
LANES_B = [1, 0, 1, 2, 1, 1.5, 3, 2]
TAIL_A = [0.375, 0.5, 0.25]  # last greens / C, time fraction
TAIL_B = [0.25, 0.625, 0.5]


def sensors(faults=DOWN, **kwargs) -> Sensors:
    s = Sensors(DefaultObservation(), faults, **kwargs)
    s.reset(["J1"], seed=0, n_cycles=4)
    return s


def expect(obs: np.ndarray, values: list[float]) -> None:
    assert obs.dtype == F32
    np.testing.assert_array_equal(obs, np.array(values, F32))


def test_without_faults_the_observation_is_the_functions_and_nothing_is_remembered():
    s = sensors(None)
    obs, missing = s.observe(SPEC, reading_a(), 0, DOWN_S)
    assert missing is False and not s.missing_flag
    expect(obs, LANES_A + TAIL_A)
    assert s.last_valid("J1") is None  # nothing could be missing
    box, plain = s.space(SPEC), DefaultObservation().space(SPEC)
    np.testing.assert_array_equal(box.low, plain.low)
    np.testing.assert_array_equal(box.high, plain.high)


def test_zeros_fill_hides_only_the_camera_data_and_sets_the_flag():
    s = sensors(fill="zeros")
    obs, missing = s.observe(SPEC, reading_a(), 0, UP_S)
    assert missing is False
    expect(obs, LANES_A + TAIL_A + [0.0])
    obs, missing = s.observe(SPEC, reading_b(), 1, DOWN_S)
    assert missing is True
    expect(obs, [0.0] * 8 + TAIL_B + [1.0])  # own greens and time stay current


def test_last_fill_is_zeros_before_any_valid_reading():
    s = sensors(fill="last")
    obs, missing = s.observe(SPEC, reading_b(), 0, DOWN_S)
    assert missing is True
    expect(obs, [0.0] * 8 + TAIL_B + [1.0])


def test_last_fill_repeats_the_last_remembered_valid_reading():
    s = sensors(fill="last")
    a = reading_a()
    s.observe(SPEC, a, 0, UP_S)
    a.queue[:] = 99.0  # the env's arrays are views that change: the sensors keep a copy
    # a valid trace sample (remember=False) does not replace the remembered boundary reading
    obs, missing = s.observe(SPEC, reading_b(), 0, UP_S + 5, remember=False)
    assert missing is False
    expect(obs, LANES_B + TAIL_B + [0.0])
    obs, missing = s.observe(SPEC, reading_b(), 1, DOWN_S)
    assert missing is True
    expect(obs, LANES_A + TAIL_B + [1.0])
    remembered = s.last_valid("J1")
    np.testing.assert_array_equal(remembered.queue, [2.0, 3.0])
    assert remembered.missing is False
    # a missing observation is never remembered; a new episode forgets
    s.observe(SPEC, reading_b(), 1, DOWN_S + 10)
    np.testing.assert_array_equal(s.last_valid("J1").queue, [2.0, 3.0])
    s.reset(["J1"], seed=0, n_cycles=4)
    assert s.last_valid("J1") is None
    obs, _ = s.observe(SPEC, reading_b(), 1, DOWN_S)
    expect(obs, [0.0] * 8 + TAIL_B + [1.0])


def test_fill_covers_outgoing_vehicles_too():
    seen = []

    class Spy(PressureObservation):
        def __call__(self, reading, spec):
            seen.append(reading)
            return super().__call__(reading, spec)

    for fill, out in (("zeros", [0.0]), ("last", [7.0])):
        s = Sensors(Spy(), DOWN, fill=fill)
        s.reset(["J1"], 0, 4)
        s.observe(SPEC, reading_a(), 0, UP_S)
        obs, missing = s.observe(SPEC, reading_b(), 1, DOWN_S)
        assert missing and seen[-1].missing
        np.testing.assert_array_equal(seen[-1].out_vehicles, out)
        pressure = [v - out[0] for v in ((0.0, 0.0) if fill == "zeros" else (4.0, 6.0))]
        expect(obs, pressure + TAIL_B + [1.0])


def test_missing_flag_on_demand_and_off_with_faults():
    flagged = sensors(None, missing_flag=True)
    obs, missing = flagged.observe(SPEC, reading_a(), 0, DOWN_S)
    assert missing is False
    expect(obs, LANES_A + TAIL_A + [0.0])
    unflagged = sensors(DOWN, missing_flag=False)  # still filled, just not marked
    obs, missing = unflagged.observe(SPEC, reading_a(), 0, DOWN_S)
    assert missing is True
    expect(obs, [0.0] * 8 + TAIL_A)
    assert unflagged.space(SPEC).shape == (11,)


def test_space_appends_the_flags_bounds():
    box = sensors().space(SPEC)
    assert box.shape == (12,) and box.dtype == F32
    np.testing.assert_array_equal(box.low, np.zeros(12, F32))
    np.testing.assert_array_equal(
        box.high, np.array([INF, INF, INF, INF, 3.0, 3.0, INF, INF, 1, 1, 1, 1], F32))
    assert box.contains(sensors().observe(SPEC, reading_a(), 0, DOWN_S)[0])


def test_random_outages_by_cycle():
    s = sensors(FaultModel.outage(1.0))
    assert s.observe(SPEC, reading_a(), 4, UP_S)[1] is True
    with pytest.raises(IndexError, match="cycle 5 outside"):
        s.observe(SPEC, reading_a(), 5, UP_S)
    only_j2 = sensors(FaultModel(RandomOutages(1.0, agents=("J2",))))
    assert only_j2.observe(SPEC, reading_a(), 0, UP_S)[1] is False


def test_bad_arguments_and_observing_before_reset_are_refused():
    assert FAULT_FILLS == ("zeros", "last")
    with pytest.raises(ValueError, match=r"fault_fill='mean'; valid: \('zeros', 'last'\)"):
        Sensors(DefaultObservation(), DOWN, fill="mean")
    with pytest.raises(ValueError, match="missing_flag='yes'; expected True, False or None"):
        Sensors(DefaultObservation(), DOWN, missing_flag="yes")
    with pytest.raises(ValueError, match=r"unknown agents \['J1'\]"):
        Sensors(DefaultObservation(), DOWN).validate(["J2"])
    with pytest.raises(RuntimeError, match="reset"):
        Sensors(DefaultObservation(), DOWN).observe(SPEC, reading_a(), 0, UP_S)


def test_the_env_asks_its_sensors(short_arterial5):
    from tsc_env import CycleSignalEnv
    from tsc_env.env import FAULT_FILLS as ENV_FILLS

    assert ENV_FILLS is FAULT_FILLS
    env = CycleSignalEnv(short_arterial5, observation="queue", faults="outage:0.5",
                         fault_fill="last")
    assert env.observation_fn is env.sensors.observation_fn and env.observation_fn.name == "queue"
    assert (env.fault_fill, env.missing_flag, env.faults.spec) == ("last", True, "outage:0.5")
    for a in env.possible_agents:
        box = env.sensors.space(env.specs[a])
        np.testing.assert_array_equal(env.observation_space(a).high, box.high)
    env.close()


# -- all agents at once: ReadingBatch, ObservationFunction.observe_batch, Sensors.observe_batch --
def batch_of_three(rng: np.random.Generator) -> ReadingBatch:
    """Three agents with 3, 1 and 2 incoming lanes, random float32 camera data (empty lanes,
    speeds above the limit included), as the env reads it: one strided column per quantity."""
    counts = {"A": 3, "B": 1, "C": 2}
    specs = {a: AgentSpec(a, tuple(f"{a}_{i}" for i in range(n)),
                          rng.uniform(5, 20, n).astype(F32), 2, np.full(2, 5.0, F32),
                          np.full(2, 60.0, F32), (f"{a}_out",), (((0, 0),), ((n - 1, 0),)))
             for a, n in counts.items()}
    layout = LaneLayout.of(specs)
    table = np.stack([rng.integers(0, 5, 6), rng.integers(0, 9, 6), rng.uniform(0, 40, 6),
                      rng.uniform(0, 300, 6)], axis=1).astype(F32)
    lanes = {"queue": table[:, 0], "vehicles": table[:, 1], "speed": table[:, 2],
             "waiting": table[:, 3], "out_vehicles": rng.integers(0, 9, 3).astype(F32)}
    greens = {a: rng.integers(5, 60, 2).astype(F32) for a in counts}
    return ReadingBatch(lanes, layout, greens, {a: 83.0 for a in counts}, 0.3)


class DoubledDefault(DefaultObservation):
    """A subclass with its own __call__: observe_batch must use it, not the vectorized one."""

    def __call__(self, reading, spec):
        return 2 * super().__call__(reading, spec)


@pytest.mark.parametrize("fn", [DefaultObservation(), QueueObservation(), PressureObservation(),
                                DoubledDefault()], ids=lambda f: type(f).__name__)
def test_observe_batch_is_one_call_per_agent_bit_for_bit(fn):
    rng = np.random.default_rng(0)
    for _ in range(20):
        batch = batch_of_three(rng)
        got = fn.observe_batch(batch, ["A", "B", "C"])
        assert list(got) == ["A", "B", "C"]
        for a, obs in got.items():
            want = fn(batch.reading(a), batch.layout.specs[a])
            assert obs.dtype == want.dtype == F32
            np.testing.assert_array_equal(obs, want)


def test_sensors_observe_batch_is_observe_per_agent():
    """Cameras up and down (A down at 150 s), both fills, flag on: the same observations, flags
    and remembered readings as asking agent by agent."""
    faults = FaultModel.schedule([("A", 100, 200)])
    for fill in FAULT_FILLS:
        batched, single = (Sensors(DefaultObservation(), faults, fill=fill) for _ in range(2))
        for s in (batched, single):
            s.reset(["A", "B", "C"], seed=0, n_cycles=4)
        rng = np.random.default_rng(1)
        for k, t in enumerate((UP_S, DOWN_S, UP_S + 200)):
            batch = batch_of_three(rng)
            got = batched.observe_batch(batch, ["A", "B", "C"], k, t)
            for a in "ABC":
                want = single.observe(batch.layout.specs[a], batch.reading(a), k, t)
                assert got[a][1] == want[1] and type(got[a][1]) is bool
                np.testing.assert_array_equal(got[a][0], want[0])
                assert got[a][0].dtype == want[0].dtype
        for a in "ABC":
            np.testing.assert_array_equal(batched.last_valid(a).queue, single.last_valid(a).queue)
