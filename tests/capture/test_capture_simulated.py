"""The simulated remote and the section 4.2 measurement, with known displacements."""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.capture import protocol
from workbench.capture.measure import (
    FULL_SWING_M, MAX_MAGNITUDE, magnitude_from_displacement, measure,
)
from workbench.capture.recording import BUTTON_B, Recording
from workbench.capture.simulated import (
    GESTURES, Trajectory, gesture_trajectory, minimum_jerk, rotation_y, simulate_gesture,
    simulate_stream, specific_force, stream_from_trajectory, stream_to_recording,
)


def straight_move(displacement, *, duration=0.7, tilt_deg=0.0, rate=100.0, rest=0.5):
    """A rest / minimum-jerk move by ``displacement`` (3,) metres / rest trajectory."""
    n_rest, n_move = int(rest * rate), int(duration * rate)
    u = (np.arange(2 * n_rest + n_move) - n_rest) / (n_move - 1)
    positions = minimum_jerk(u)[:, None] * np.asarray(displacement, dtype=float)
    rotations = rotation_y(np.full(u.shape, math.radians(tilt_deg)))
    return Trajectory(positions, rotations, n_rest - 5, n_rest + n_move + 5, rate)


def test_at_least_eight_gestures_all_well_formed():
    assert len(GESTURES) >= 8 and len(set(GESTURES)) == len(GESTURES)
    for name in GESTURES:
        recording = simulate_gesture(name)
        assert recording.label == name and recording.source == "simulated"
        assert recording.rate == 100.0
        np.testing.assert_allclose(np.diff(recording.t), 0.01, atol=1e-12)
        first, stop = recording.press_window()
        held = recording.pressed()
        assert held[first:stop].all() and held.sum() == stop - first  # one press
        assert first >= 30 and recording.n_samples - stop >= 30      # rest around it
        # At rest the remote feels 1 g, on z when held flat.
        rest = recording.accel[:first]
        np.testing.assert_allclose(rest.mean(axis=0), [0, 0, 1], atol=0.02)
        # During the gesture the hand accelerates.
        assert np.abs(recording.accel[first:stop] - [0, 0, 1]).max() > 0.3


def test_quantised_to_ten_bits_with_the_calibration():
    stream = simulate_stream("circle", seed=4)
    assert stream.raw.dtype == np.int64 and stream.raw.min() >= 0 and stream.raw.max() <= 1023
    assert (stream.raw[:, 1:] % 2 == 0).all()          # y and z have no bit 0
    assert stream.calibration.zero == (531, 520, 536)
    recording = stream_to_recording(stream, "circle")
    steps = np.diff(np.unique(recording.accel[:, 0]))
    assert steps.min() == pytest.approx(1 / (636 - 531))   # one count in g
    assert recording.calibration == {"zero": [531, 520, 536], "one_g": [636, 628, 638],
                                     "origin": "eeprom-0x16"}
    # What the driver would decode from the report bytes is the same number.
    buttons, raw = protocol.decode_accel_report(protocol.encode_accel_report(4, stream.raw[80]))
    assert raw == tuple(stream.raw[80]) and buttons == BUTTON_B


def test_deterministic_per_seed_and_varied_across_seeds():
    a, b = simulate_gesture("swipe_right", seed=3), simulate_gesture("swipe_right", seed=3)
    np.testing.assert_array_equal(a.accel, b.accel)
    c = simulate_gesture("swipe_right", seed=4)
    assert a.n_samples != c.n_samples or not np.array_equal(a.accel, c.accel)
    with pytest.raises(ValueError, match="unknown gesture 'wave'"):
        simulate_gesture("wave")
    with pytest.raises(ValueError, match="positive"):
        simulate_gesture("circle", speed=0)


def test_speed_size_tilt_do_what_they_say():
    base = measure(simulate_gesture("push", variation=0))
    fast = measure(simulate_gesture("push", speed=2.0, variation=0))
    big = measure(simulate_gesture("push", size=1.5, variation=0))
    assert fast.duration_s < 0.75 * base.duration_s
    assert big.displacement_m == pytest.approx(1.5 * base.displacement_m, rel=0.05)
    tilted = simulate_gesture("push", tilt_deg=90, variation=0)
    rest = tilted.accel[: tilted.press_window()[0]].mean(axis=0)
    np.testing.assert_allclose(np.abs(rest), [1, 0, 0], atol=0.03)  # gravity moved to x


def test_rotating_frame_turns_gravity():
    """A remote rolled 90 degrees feels gravity on x and the hand's sideways push on z."""
    n = 50
    positions = np.zeros((n, 3))
    positions[:, 0] = 0.5 * (np.arange(n) / 100.0) ** 2  # 1 m/s^2 to the right
    force = specific_force(positions, rotation_y(np.full(n, math.pi / 2)), 100.0)
    np.testing.assert_allclose(force[1:-1], [[-1.0, 0, 1 / 9.80665]] * (n - 2), atol=1e-9)


@pytest.mark.parametrize("displacement, tilt", [
    ((0.5, 0.0, 0.0), 0.0),
    ((0.0, 0.3, 0.0), 25.0),
    ((-0.2, 0.0, -0.4), -40.0),
    ((0.1, 0.1, 0.1), 10.0),
    ((0.8, 0.0, 0.3), 0.0),
])
def test_known_displacement_within_five_percent(displacement, tilt):
    trajectory = straight_move(displacement, tilt_deg=tilt)
    recording = stream_to_recording(stream_from_trajectory(trajectory, seed=11), "move")
    result = measure(recording)
    expected = float(np.linalg.norm(displacement))
    assert result.displacement_m == pytest.approx(expected, rel=0.05)
    # Net displacement in the remote's frame: the world move rotated by -tilt.
    world = trajectory.rotations[0] @ np.asarray(result.net_displacement_m)
    np.testing.assert_allclose(world, displacement, atol=0.05 * expected)
    assert result.duration_s == pytest.approx(result.n_samples / 100.0)
    assert result.n_samples == trajectory.release - trajectory.press


def test_circle_without_wrist_roll_measures_its_diameter():
    recording = simulate_gesture("circle", variation=0, seed=2)
    result = measure(recording)
    assert result.displacement_m == pytest.approx(2 * 0.20, rel=0.05)
    assert result.path_length_m == pytest.approx(2 * math.pi * 0.20, rel=0.05)
    assert np.linalg.norm(result.net_displacement_m) < 0.05  # back where it began


def test_drift_removed_with_zero_velocity_at_both_ends():
    """A gravity estimate off by 0.02 g would make 0.3 m of error by double integration
    in 1.7 s; the zero-velocity correction keeps the result within 5 %."""
    trajectory = straight_move((0.4, 0, 0), duration=0.7)
    clean = stream_to_recording(stream_from_trajectory(trajectory, noise_g=0.0), "m")
    accel = clean.accel.copy()
    first, stop = clean.press_window()
    accel[first:stop, 0] += 0.02                           # bias only during the order
    biased = Recording(t=clean.t, accel=accel, buttons=clean.buttons, rate=100.0)
    assert measure(biased).displacement_m == pytest.approx(0.4, rel=0.05)


def test_gesture_sizes_are_measured():
    for name, reach in (("swipe_left", 1.0), ("swipe_up", 1.0), ("push", 1.0),
                        ("down_then_right", math.sqrt(2))):   # an L ends sqrt(2) away
        for seed in (0, 5):
            recording = simulate_gesture(name, seed=seed)
            assert measure(recording).displacement_m == pytest.approx(
                reach * recording.metadata["extent_m"], rel=0.05), (name, seed)


def test_recording_without_buttons_or_rest():
    recording = simulate_gesture("swipe_right", variation=0)
    first, stop = recording.press_window()
    inner = Recording(t=recording.t[first:stop], accel=recording.accel[first:stop])
    result = measure(inner)
    assert result.window == (0, stop - first)
    assert result.displacement_m == pytest.approx(0.45, rel=0.05)
    with pytest.raises(ValueError, match="at least 3"):
        measure(Recording(t=[0, 0.01], accel=np.zeros((2, 3))))


def test_magnitude_mapping():
    assert magnitude_from_displacement(0.0) == 1.0
    assert magnitude_from_displacement(FULL_SWING_M) == pytest.approx(3.0)
    values = [magnitude_from_displacement(d) for d in np.linspace(0, 5, 50)]
    assert all(b > a for a, b in zip(values, values[1:])) and values[-1] < MAX_MAGNITUDE
    for bad in (-0.1, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="displacement"):
            magnitude_from_displacement(bad)
    result = measure(simulate_gesture("swipe_right"))
    assert result.magnitude == pytest.approx(magnitude_from_displacement(result.displacement_m))
    data = result.to_json()
    assert set(data) >= {"magnitude", "displacement_m", "duration_s", "n_samples"}
    assert isinstance(data["window"], list)


def test_trajectory_metadata():
    trajectory = gesture_trajectory("shake", seed=1, speed=1.2, size=0.9, tilt_deg=15)
    assert trajectory.metadata["gesture"] == "shake" and trajectory.metadata["tilt_deg"] == 15
    assert trajectory.positions.shape == (trajectory.rotations.shape[0], 3)


def test_person_model_stays_within_its_documented_ranges():
    from workbench.capture import simulated

    draws = [simulated.PersonModel(person).performance(gesture, session, repetition)
             for person in range(4) for gesture in ("circle", "push")
             for session in range(1, 4) for repetition in range(1, 4)]
    speeds = [d.speed for d in draws]
    assert min(speeds) >= 0.6 and max(speeds) <= 1.6 and max(speeds) / min(speeds) > 1.4
    assert all(0.7 <= d.size <= 1.3 and abs(d.tilt_deg) <= 20 for d in draws)
    assert all(sum(abs(a) for a in d.warp) < simulated.UNEVEN_TEMPO + 1e-12 for d in draws)
    assert all(-0.05 <= d.press_lead_s <= 0.35 and 0.2 <= d.rest_before_s <= 0.8 for d in draws)
    # the same person, session and repetition give the same performance
    model = simulated.PersonModel(3)
    assert model.performance("push", 2, 5) == model.performance("push", 2, 5)
    a, b = model.record("push", 2, 5), model.record("push", 2, 5)
    assert np.array_equal(a.accel, b.accel) and a.metadata["session"] == 2


def test_uneven_tempo_is_monotone_and_keeps_the_ends():
    from workbench.capture.simulated import uneven_tempo

    u = np.linspace(-0.2, 1.2, 141)
    warped = uneven_tempo(u, (0.2, -0.1))
    inside = (u >= 0) & (u <= 1)
    assert np.all(np.diff(warped[inside]) > 0)
    assert warped[inside][0] == 0.0 and warped[inside][-1] == pytest.approx(1.0)
    assert np.array_equal(warped[~inside], u[~inside])
    rate = np.gradient(warped[inside], u[inside])
    # w'(u) = 1 + 0.2 cos(pi u) - 0.1 cos(2 pi u): 1.15 at cos(pi u) = 1/2, 0.7 at u = 1
    assert rate.max() == pytest.approx(1.15, abs=0.01) and rate.min() == pytest.approx(0.7, abs=0.01)
    with pytest.raises(ValueError, match="less than 1"):
        uneven_tempo(u, (0.6, 0.5))


def test_tremor_has_the_asked_acceleration_level():
    from workbench.capture.simulated import STANDARD_GRAVITY, tremor

    rate = 100.0
    displacement = tremor(2000, rate, 0.02, seed=4)
    acceleration = np.diff(displacement, 2, axis=0) * rate ** 2 / STANDARD_GRAVITY
    assert acceleration.std(axis=0) == pytest.approx([0.02] * 3, rel=0.2)
    assert np.all(tremor(10, rate, 0.0, seed=1) == 0)
