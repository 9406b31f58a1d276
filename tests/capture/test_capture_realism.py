"""The simulated remote against people recorded with a real Wii Remote.

The UCR GestureWiimote data (../shared/data/gestures/wiimote-ucr: 10 people, 10
gestures, one file per axis) has the same kinds of gestures as the simulated
vocabulary. Peak-to-peak acceleration on a gesture's own axis, the order's
length and the reading at rest must look alike; the test skips without the data.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest

from workbench.capture.simulated import simulate_gesture

pytestmark = pytest.mark.shared_data

# UCR class -> (simulated gesture, axis index of its main movement)
UCR_CLASSES = {
    2: ("shake", 0), 3: ("swipe_right", 0), 4: ("swipe_left", 0), 5: ("swipe_up", 2),
    6: ("swipe_down", 2), 7: ("circle", 0), 8: ("circle", 0), 9: ("push", 1), 10: ("pull", 1),
}


def _read_axis(folder, axis: str) -> dict:
    by_class = defaultdict(list)
    for line in (folder / axis / "TRAIN.tsv").read_text(encoding="utf-8").splitlines():
        fields = line.split("\t")
        values = np.array([float(v) for v in fields[1:] if v not in ("", "NaN")])
        by_class[int(float(fields[0]))].append(values)
    return by_class


@pytest.fixture(scope="module")
def real(request):
    from tests.conftest import UCR_WIIMOTE, require_shared

    folder = require_shared(UCR_WIIMOTE)
    return {axis: _read_axis(folder, axis) for axis in "XYZ"}


def _simulated(name):
    return [simulate_gesture(name, seed=seed) for seed in range(5)]


@pytest.mark.parametrize("ucr_class", sorted(UCR_CLASSES))
def test_accelerations_and_lengths_look_like_real_people(real, ucr_class):
    name, axis = UCR_CLASSES[ucr_class]
    people = real["XYZ"[axis]][ucr_class]
    real_range = np.median([v.max() - v.min() for v in people])
    real_length = np.median([v.size for v in people])
    orders = [r.trimmed() for r in _simulated(name)]
    simulated_range = np.median([np.ptp(r.accel[:, axis]) for r in orders])
    simulated_length = np.median([r.n_samples for r in orders])
    assert 0.6 < simulated_range / real_range < 1.6, (name, simulated_range, real_range)
    assert 0.5 < simulated_length / real_length < 2.0, (name, simulated_length, real_length)


def test_at_rest_both_read_one_g_on_z(real):
    start = {axis: np.median([v[:3].mean() for values in real[axis].values() for v in values])
             for axis in "XYZ"}
    simulated = np.median([r.accel[r.press_window()[0]] for r in _simulated("push")], axis=0)
    assert abs(start["Z"] - 1.0) < 0.15 and abs(simulated[2] - 1.0) < 0.05
    assert abs(start["X"]) < 0.15 and abs(start["Y"]) < 0.15
    assert np.all(np.abs(simulated[:2]) < 0.05)


# One person's spread across sessions, against ten people's (an upper bound).
def _log_spread(values) -> float:
    return float(np.std(np.log(np.asarray(values, dtype=np.float64))))


@pytest.mark.parametrize("ucr_class", [3, 5, 7, 9])
def test_one_persons_spread_is_below_ten_peoples(real, ucr_class):
    from workbench.capture.simulated import PersonModel

    name, axis = UCR_CLASSES[ucr_class]
    people = real["XYZ"[axis]][ucr_class]
    real_duration = _log_spread([v.size for v in people])
    real_size = _log_spread([np.ptp(v) for v in people])
    for person in (1, 2):
        model = PersonModel(person)
        orders = [model.record(name, session, repetition).trimmed()
                  for session in range(1, 5) for repetition in range(1, 4)]
        duration = _log_spread([r.n_samples for r in orders])
        size = _log_spread([np.ptp(r.accel[:, axis]) for r in orders])
        # within the real spread of ten people, and not a copy of one performance
        assert 0.15 * real_duration < duration < real_duration, (name, duration, real_duration)
        assert 0.1 * real_size < size < real_size, (name, size, real_size)
