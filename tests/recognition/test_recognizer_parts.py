"""The recogniser's helpers against values worked out by hand or by scipy: the
gesture arrays, the still-ends cut, the skip chain, the padded templates, the
pose match (scipy's Rotation.align_vectors as the shortest rotation)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests.recognition.forward_oracle import forward_log
from workbench.recognition.hmm import GaussianMixtureHMM, ModelBank
from workbench.recognition.recognizer import (_STATE_BUCKETS, _arc_matrix, _padded, _padded_bank,
                                              _shortest_arc, gesture_array, is_motionless,
                                              match_pose, match_poses, pose_maps, pose_of,
                                              skip_transitions, trim_still_ends)


# ------------------------------------------------------------ gesture arrays
class _FakeRecording:
    """What gesture_array needs of a Recording: ``accel`` and ``trimmed()``."""

    def __init__(self, accel, window):
        self.accel = accel
        self._window = window

    def trimmed(self):
        return SimpleNamespace(accel=self.accel[self._window])


def test_gesture_array_takes_the_press_window_of_a_recording():
    accel = np.arange(30, dtype=np.int32).reshape(10, 3)
    array = gesture_array(_FakeRecording(accel, slice(2, 6)))
    assert array.dtype == np.float64
    assert array.tolist() == accel[2:6].tolist()
    # an object with trimmed() but no accel is read as an array, and fails as one
    with pytest.raises((TypeError, ValueError)):
        gesture_array(SimpleNamespace(trimmed=lambda: None))


def test_gesture_array_of_arrays():
    one_axis = gesture_array([1, 2, 3])
    assert one_axis.shape == (3, 1) and one_axis.dtype == np.float64
    assert one_axis[:, 0].tolist() == [1.0, 2.0, 3.0]
    two = gesture_array(np.ones((4, 2), dtype=np.int64))
    assert two.shape == (4, 2) and two.dtype == np.float64
    with pytest.raises(ValueError, match=r"\(n, d\) array, got shape \(2, 3, 4\)"):
        gesture_array(np.zeros((2, 3, 4)))


def test_is_motionless_by_the_resolution_rule():
    # spread <= 1e-6 * (1 + max |value|) on every axis
    assert is_motionless(np.zeros((1, 3)))                 # a single sample cannot move
    assert is_motionless(np.zeros((0, 3)))
    assert not is_motionless(np.array([[0.0], [1.0]]))    # two samples can
    still = np.zeros((5, 2))
    still[:, 1] = 1.0
    assert is_motionless(still)
    # near zero the allowance is 1e-6 (not 1e-6 x |value|)
    near_zero = np.zeros((5, 1))
    near_zero[2] = 5e-7
    assert is_motionless(near_zero)
    near_zero[2] = 2e-6
    assert not is_motionless(near_zero)
    # at -100 the allowance is 1.01e-4 (the size, not the signed value)
    negative = np.full((5, 1), -100.0)
    negative[3] += 5e-5
    assert is_motionless(negative)
    negative[3] += 1e-4
    assert not is_motionless(negative)
    # every axis must be still: one moving axis is movement
    one_moving = np.zeros((5, 3))
    one_moving[:, 2] = np.linspace(0.0, 1.0, 5)
    assert not is_motionless(one_moving)
    assert isinstance(is_motionless(one_moving), bool)


# ------------------------------------------------------------- still ends
def _rest_move_rest(n_before, n_move, n_after, before=(0.0, 0.0, 1.0), after=(0.0, 0.0, 1.0),
                    amplitude=0.5):
    move = np.zeros((n_move, 3))
    move[:, 0] = amplitude * np.sin(np.linspace(0.0, np.pi, n_move + 2)[1:-1])
    move[:, 1] = np.linspace(before[1], after[1], n_move)
    move[:, 2] = np.linspace(before[2], after[2], n_move)
    return np.concatenate([np.tile(before, (n_before, 1)), move, np.tile(after, (n_after, 1))])


def _moving(gesture, reference, still_g=0.08):
    return np.flatnonzero(np.abs(gesture - reference).max(axis=1) > still_g)


def test_trim_keeps_two_still_samples_each_side():
    gesture = _rest_move_rest(30, 40, 30)
    moving = _moving(gesture, gesture[0])
    first, last = moving[0], moving[-1]
    assert np.array_equal(trim_still_ends(gesture), gesture[first - 2:last + 3])
    assert np.array_equal(trim_still_ends(gesture, keep=0), gesture[first:last + 1])
    assert np.array_equal(trim_still_ends(gesture, keep=5), gesture[first - 5:last + 6])
    # a looser still band starts the movement later
    loose = _moving(gesture, gesture[0], still_g=0.3)
    assert np.array_equal(trim_still_ends(gesture, still_g=0.3),
                          gesture[loose[0] - 2:loose[-1] + 3])
    assert loose[0] > first


def test_trim_measures_the_end_from_the_reading_at_the_release():
    # the remote is put down differently: the last rest is 0.2 g off the first
    gesture = _rest_move_rest(30, 40, 30, after=(0.0, 0.2, 0.98))
    from_end = _moving(gesture, gesture[-1])
    from_start = _moving(gesture, gesture[0])
    assert from_start[-1] == len(gesture) - 1          # the end rest differs from the start's
    expected = gesture[from_start[0] - 2:from_end[-1] + 3]
    assert np.array_equal(trim_still_ends(gesture), expected)


def test_trim_reads_the_rest_as_the_median_of_three_per_axis():
    gesture = _rest_move_rest(30, 40, 30)
    # the first three readings scatter by 0.05 g about the rest on two axes, in
    # different orders; the median is the rest, the lowest or highest is 0.05 off
    gesture[:3, 2] = [0.95, 1.0, 1.05]
    gesture[:3, 1] = [0.05, -0.05, 0.0]
    gesture[-3:, 2] = [1.05, 0.95, 1.0]
    gesture[-3:, 1] = [0.0, 0.05, -0.05]
    # 0.05 from the median passes, 0.1 from the extreme would not (still_g 0.08)
    moving = _moving(gesture[3:-3], gesture[3]) + 3
    assert np.array_equal(trim_still_ends(gesture), gesture[moving[0] - 2:moving[-1] + 3])


def test_trim_leaves_short_or_still_gestures_alone():
    still = np.tile([0.0, 0.0, 1.0], (50, 1))
    assert np.array_equal(trim_still_ends(still), still)
    for n in (1, 2, 5, 7):                                 # fewer than 8 samples
        short = np.linspace(0.0, 3.0, 3 * n).reshape(n, 3)
        assert np.array_equal(trim_still_ends(short), short)
    # the movement still going at the release: the last sample differs from the
    # median of the last three, so the cut would end past the last sample; it ends
    # there, and what is left (9 of 40 samples) is too short to be the gesture
    gesture = np.tile([0.0, 0.0, 1.0], (40, 1))
    gesture[33:39, 0] = 0.5
    assert np.array_equal(trim_still_ends(gesture), gesture)
    # a movement from the second sample (the median of the first three is then
    # moving, the first sample differs from it): the cut may not start before 0
    gesture = np.tile([0.0, 0.0, 1.0], (40, 1))
    gesture[1:21, 0] = 0.5
    assert np.array_equal(trim_still_ends(gesture), gesture[:23])


def _spike(n, start, length):
    gesture = np.tile([0.0, 0.0, 1.0], (n, 1))
    gesture[start:start + length, 0] = 0.5
    return gesture


def test_trim_keeps_at_least_a_quarter_and_eight_samples():
    # n = 100: the cut must keep at least 25 samples, else nothing is cut
    kept_25 = _spike(100, 40, 21)             # moving 40..60, kept 38..62: 25 samples
    assert np.array_equal(trim_still_ends(kept_25), kept_25[38:63])
    kept_24 = _spike(100, 40, 20)             # 24 samples would be kept: too few
    assert np.array_equal(trim_still_ends(kept_24), kept_24)
    # n = 20: a quarter is 5, the floor of 8 samples decides
    kept_8 = _spike(20, 8, 4)                 # moving 8..11, kept 6..13: 8 samples
    assert np.array_equal(trim_still_ends(kept_8), kept_8[6:14])
    kept_7 = _spike(20, 8, 3)
    assert np.array_equal(trim_still_ends(kept_7), kept_7)


# ------------------------------------------------------------ skip chain
def test_skip_transitions_by_hand():
    start, transmat = skip_transitions(4, 1, 10)
    # stay = 1 - 4/10 = 0.6; one jump allowed, weights 1 and 1/2
    assert start.tolist() == [1.0, 0.0, 0.0, 0.0]
    expected = np.array([[0.6, 0.4 * 2 / 3, 0.4 / 3, 0.0],
                         [0.0, 0.6, 0.4 * 2 / 3, 0.4 / 3],
                         [0.0, 0.0, 0.6, 0.4],
                         [0.0, 0.0, 0.0, 1.0]])
    assert np.allclose(transmat, expected, rtol=0, atol=1e-15)
    # no jumps: a plain left-right chain
    _, plain = skip_transitions(3, 0, 12)
    assert np.allclose(plain, [[0.75, 0.25, 0.0], [0.0, 0.75, 0.25], [0.0, 0.0, 1.0]],
                       rtol=0, atol=1e-15)
    # three jumps: weights 1, 1/2, 1/4, 1/8 over the reachable states
    _, wide = skip_transitions(6, 3, 12)
    assert np.allclose(wide[0], [0.5, 0.5 * 8 / 15, 0.5 * 4 / 15, 0.5 * 2 / 15, 0.5 / 15, 0.0],
                       rtol=0, atol=1e-15)
    assert np.allclose(wide[3], [0, 0, 0, 0.5, 0.5 * 2 / 3, 0.5 / 3], rtol=0, atol=1e-15)
    assert wide[5].tolist() == [0, 0, 0, 0, 0, 1.0]


def test_skip_transitions_clip_the_stay_probability():
    _, fast = skip_transitions(4, 1, 2)        # 1 - 4/2 < 0.5: clipped to 0.5
    assert fast[0, 0] == 0.5 and fast[1, 1] == 0.5
    _, slow = skip_transitions(4, 1, 1000)     # 1 - 4/1000 > 0.95: clipped to 0.95
    assert slow[0, 0] == pytest.approx(0.95) and slow[0, 1] == pytest.approx(0.05 * 2 / 3)
    _, empty = skip_transitions(3, 1, 0)       # no frames: read as one frame
    assert empty[0, 0] == 0.5
    start, single = skip_transitions(1, 2, 10)
    assert start.tolist() == [1.0] and single.tolist() == [[1.0]]
    assert skip_transitions(4.0, 1.0, 10)[1].shape == (4, 4)


# -------------------------------------------------------- padded templates
def _left_right_model(n_states, rng, n_features=2):
    startprob, transmat = skip_transitions(n_states, 1, 3 * n_states)
    means = rng.normal(size=(n_states, 1, n_features))
    covars = 0.5 + rng.random((n_states, 1, n_features))
    return GaussianMixtureHMM.from_parameters(startprob, transmat, np.ones((n_states, 1)),
                                              means, covars, covariance_type="diag")


def test_padding_adds_unreachable_states_and_keeps_the_score():
    rng = np.random.default_rng(3)
    model = _left_right_model(3, rng)
    padded = _padded(model, 5)
    assert padded.n_states == 5 and padded.covariance_type == "diag"
    assert padded.startprob_.tolist() == [0, 0, 1, 0, 0]
    assert np.array_equal(padded.transmat_[:2, :2], np.eye(2))
    assert np.array_equal(padded.transmat_[2:, 2:], model.transmat_)
    assert not padded.transmat_[2:, :2].any() and not padded.transmat_[:2, 2:].any()
    for extra in range(2):      # the padding copies the first state's emission
        assert np.array_equal(padded.means_[extra], model.means_[0])
        assert np.array_equal(padded.covars_[extra], model.covars_[0])
        assert np.array_equal(padded.weights_[extra], model.weights_[0])
    assert np.array_equal(padded.means_[2:], model.means_)
    x = rng.normal(size=(9, 2))
    for end in (False, True):
        expected = forward_log(model.startprob_, model.transmat_, model.means_[:, 0],
                                model.covars_[:, 0], x, end)
        got = ModelBank([padded]).score(x[None], end_in_last_state=end)[0, 0]
        assert got == pytest.approx(expected, rel=1e-10)
    assert _padded(model, 3) is model and _padded(model, 2) is model


def test_padded_bank_sizes_and_scores():
    assert _STATE_BUCKETS[:6] == [2, 3, 4, 6, 8, 12] and _STATE_BUCKETS[-1] == 3072
    rng = np.random.default_rng(4)
    models = [_left_right_model(s, rng) for s in (3, 5, 7, 9)]
    x = rng.normal(size=(2, 11, 2))
    expected = np.array([[forward_log(m.startprob_, m.transmat_, m.means_[:, 0],
                                       m.covars_[:, 0], seq, True) for seq in x] for m in models])
    bucketed = _padded_bank(models)
    assert sorted(g["S"] for g in bucketed.groups) == [3, 6, 8, 12]
    one = _padded_bank(models, one_size=True)
    assert [g["S"] for g in one.groups] == [9]
    for bank in (bucketed, one):
        assert np.allclose(bank.score(x, end_in_last_state=True), expected, rtol=1e-10)
    # one size, or an ergodic model among them: no padding at all
    same = [_left_right_model(4, rng) for _ in range(2)]
    assert [g["S"] for g in _padded_bank(same, one_size=True).groups] == [4]
    ergodic = GaussianMixtureHMM.from_parameters(np.full(2, 0.5), np.full((2, 2), 0.5),
                                                 np.ones((2, 1)), rng.normal(size=(2, 1, 2)),
                                                 np.ones((2, 1, 2)), covariance_type="diag")
    mixed = _padded_bank([models[0], ergodic])
    assert sorted(g["S"] for g in mixed.groups) == [2, 3]


# --------------------------------------------------------------- pose match
def _minimal_rotation(a, b):
    """scipy's rotation taking the direction of a onto b's (minimal for one pair)."""
    rotation, _ = Rotation.align_vectors(np.asarray(b)[None], np.asarray(a)[None])
    return rotation.as_matrix()


def _expected_match(gesture, sample_mean, sample_size):
    mean = gesture.mean(axis=0)
    size = np.sqrt(np.mean(np.sum((gesture - mean) ** 2, axis=1)))
    rotation = _minimal_rotation(mean, sample_mean)
    return ((gesture - mean) * (sample_size / size) + mean) @ rotation.T


@pytest.fixture(scope="module")
def tilted_pair():
    rng = np.random.default_rng(11)
    t = np.linspace(0.0, 1.0, 50)[:, None]
    gesture = np.array([0.1, -0.2, 0.95]) + 0.4 * np.sin(2 * np.pi * t * [1.0, 2.0, 0.5]) \
        + 0.01 * rng.normal(size=(50, 3))
    sample = np.array([-0.3, 0.4, 0.8]) + 0.7 * np.cos(2 * np.pi * t * [0.5, 1.0, 1.5])
    return gesture, sample


def test_pose_of_by_hand():
    sample = np.array([[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [1.0, 3.0, 1.0], [1.0, -3.0, 1.0]])
    mean, size = pose_of(sample)
    assert mean.tolist() == [1.0, 0.0, 1.0]
    # squared distances to the mean: 1, 1, 9, 9 -> RMS sqrt(20 / 4)
    assert size == pytest.approx(np.sqrt(5.0), rel=1e-15)
    assert pose_of([[1, 2], [3, 4]])[1] == pytest.approx(np.sqrt(2.0))


def test_match_pose_turns_by_the_shortest_rotation_and_scales(tilted_pair):
    gesture, sample = tilted_pair
    mean, size = pose_of(sample)
    expected = _expected_match(gesture, mean, size)
    assert np.allclose(match_pose(gesture, sample), expected, atol=1e-12)
    matched = match_pose(gesture, sample)
    assert np.allclose(matched.mean(axis=0) / np.linalg.norm(matched.mean(axis=0)),
                       mean / np.linalg.norm(mean), atol=1e-12)
    assert pose_of(matched)[1] == pytest.approx(size, rel=1e-12)
    # against several samples at once: the same maps, each by scipy's rotation
    others = [sample, sample[::-1] * [1.0, -1.0, 0.5] + [0.0, 0.0, 0.6], gesture * 0.5]
    means = np.array([pose_of(o)[0] for o in others])
    sizes = np.array([pose_of(o)[1] for o in others])
    together = match_poses(gesture, means, sizes)
    assert together.shape == (3,) + gesture.shape
    for k in range(3):
        assert np.allclose(together[k], _expected_match(gesture, means[k], sizes[k]), atol=1e-12)


def test_pose_maps_apply_to_frames_of_any_leading_shape(tilted_pair):
    gesture, sample = tilted_pair
    means, sizes = np.array([pose_of(sample)[0], [0.0, 0.0, 2.0]]), np.array([0.3, 1.2])
    maps = pose_maps(gesture, means, sizes)
    frames = gesture[::5].reshape(2, 5, 3)
    out = maps(frames)
    assert out.shape == (2, 2, 5, 3)
    full = match_poses(gesture, means, sizes)
    assert np.allclose(out[:, 0], full[:, :25:5], atol=1e-12)
    assert np.allclose(out[:, 1], full[:, 25::5], atol=1e-12)


def test_match_pose_with_small_gravity_readings(tilted_pair):
    # readings of 0.5 g still have a direction: they are turned, not left alone
    gesture, sample = tilted_pair
    gesture = (gesture - gesture.mean(axis=0)) + [0.0, 0.3, 0.4]
    sample_mean = np.array([0.4, 0.0, 0.3])
    expected = _expected_match(gesture, sample_mean, 0.5)
    assert np.allclose(match_poses(gesture, sample_mean[None], np.array([0.5]))[0], expected,
                       atol=1e-12)
    two = match_poses(gesture, np.array([sample_mean, [0.0, -0.5, 0.0]]), np.array([0.5, 0.5]))
    assert np.allclose(two[0], expected, atol=1e-12)
    assert np.allclose(two[1], _expected_match(gesture, [0.0, -0.5, 0.0], 0.5), atol=1e-12)


def test_match_poses_leaves_a_sample_without_gravity_unturned(tilted_pair):
    gesture, sample = tilted_pair
    mean = gesture.mean(axis=0)
    size = np.sqrt(np.mean(np.sum((gesture - mean) ** 2, axis=1)))
    means = np.array([pose_of(sample)[0], [0.0, 0.0, 0.0]])
    together = match_poses(gesture, means, np.array([1.0, 1.0]))
    assert np.allclose(together[0], _expected_match(gesture, means[0], 1.0), atol=1e-12)
    # no direction to turn to: only the size is matched
    assert np.allclose(together[1], mean + (gesture - mean) / size, atol=1e-12)
    alone = match_poses(gesture, means[1:], np.array([1.0]))
    assert np.allclose(alone[0], together[1], atol=1e-12)
    # a gesture without gravity is only scaled against every sample
    centred = gesture - mean
    for k_means in (means[:1], means):
        scaled = match_poses(centred, k_means, np.full(len(k_means), 2.0))
        assert np.allclose(scaled, centred * 2.0 / size, atol=1e-12)


def test_match_poses_keeps_the_size_of_still_gestures_and_samples(tilted_pair):
    gesture, sample = tilted_pair
    mean = gesture.mean(axis=0)
    sample_mean = pose_of(sample)[0]
    rotation = _minimal_rotation(mean, sample_mean)
    # a sample of no size: the gesture keeps its size, and is only turned
    kept = match_poses(gesture, sample_mean[None], np.array([0.0]))[0]
    assert np.allclose(kept, gesture @ rotation.T, atol=1e-12)
    kept_small = match_poses(gesture, sample_mean[None], np.array([0.5]))[0]
    assert np.allclose(kept_small, _expected_match(gesture, sample_mean, 0.5), atol=1e-12)
    # a still gesture is only turned, whatever the sample's size
    still = np.tile(mean, (10, 1))
    assert np.allclose(match_poses(still, sample_mean[None], np.array([2.0]))[0],
                       still @ rotation.T, atol=1e-12)
    # a small movement (0.5 of RMS) is still scaled
    small = mean + 0.5 * (gesture - mean) / np.sqrt(np.mean(np.sum((gesture - mean) ** 2, 1)))
    assert pose_of(match_poses(small, mean[None], np.array([2.0]))[0])[1] == pytest.approx(2.0)
    # an empty gesture comes back empty, once per sample
    empty = match_poses(np.zeros((0, 3)), np.ones((2, 3)), np.ones(2))
    assert empty.shape == (2, 0, 3) and empty.dtype == np.float64
    assert match_poses(np.zeros((0, 3), dtype=np.int64), np.ones((1, 3)), np.ones(1)).dtype \
        == np.float64


def test_match_pose_of_other_axis_counts_only_scales():
    gesture = np.array([[0.0, 1.0], [2.0, 1.0], [1.0, 3.0], [1.0, -1.0]])     # size sqrt(2.5)
    sample = np.array([[5.0, 5.0], [5.0, 7.0]])                               # size 1
    expected = gesture.mean(axis=0) + (gesture - gesture.mean(axis=0)) / np.sqrt(2.5)
    assert np.allclose(match_pose(gesture, sample), expected, atol=1e-12)
    both = match_poses(gesture, np.array([[5.0, 6.0], [0.0, 1.0]]), np.array([1.0, 2.0]))
    assert np.allclose(both[1], gesture.mean(axis=0) + 2 * (gesture - gesture.mean(axis=0))
                       / np.sqrt(2.5), atol=1e-12)


def test_shortest_arc_against_scipy():
    rng = np.random.default_rng(5)
    for _ in range(20):
        a, b = rng.normal(size=3) * rng.uniform(0.2, 3.0), rng.normal(size=3) * rng.uniform(0.2, 3)
        assert np.allclose(_shortest_arc(a, b), _minimal_rotation(a, b), atol=1e-12)
    # small vectors still have a direction
    a, b = np.array([0.3, 0.0, 0.0]), np.array([0.0, 0.0, 0.4])
    assert np.allclose(_shortest_arc(a, b), _minimal_rotation(a, b), atol=1e-12)
    # no direction: the identity (a length of 1e-9 counts as none)
    assert np.array_equal(_shortest_arc(np.zeros(3), b), np.eye(3))
    assert np.array_equal(_shortest_arc(b, np.zeros(3)), np.eye(3))
    assert np.array_equal(_shortest_arc(np.array([1e-9, 0.0, 0.0]), b), np.eye(3))
    assert np.array_equal(_shortest_arc(b, np.array([1e-9, 0.0, 0.0])), np.eye(3))
    # opposite short vectors: still the half turn (the cosine is -1 whatever the lengths)
    short = _shortest_arc(np.array([0.3, 0.0, 0.0]), np.array([-0.4, 0.0, 0.0]))
    assert np.allclose(short @ [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], atol=1e-12)
    assert np.allclose(short @ short.T, np.eye(3), atol=1e-12)
    # opposite directions: a half turn about an axis across them
    a = np.array([0.2, -0.5, 0.8])
    half = _shortest_arc(a, -2.0 * a)
    assert np.allclose(half @ (a / np.linalg.norm(a)), -a / np.linalg.norm(a), atol=1e-12)
    assert np.allclose(half @ half.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(half) == pytest.approx(1.0)
    assert np.trace(half) == pytest.approx(-1.0)          # a rotation by 180 degrees
    # nearly opposite, but not within 1e-9: the ordinary formula, still scipy's
    c = np.array([1.0, 1e-3, 0.0])
    assert np.allclose(_shortest_arc(c, [-1.0, 0.0, 0.0]),
                       _minimal_rotation(c, [-1.0, 0.0, 0.0]), atol=1e-9)


def test_arc_matrix_against_scipy():
    rng = np.random.default_rng(6)
    for _ in range(10):
        a, b = rng.normal(size=3), rng.normal(size=3)
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        assert np.allclose(_arc_matrix(*a, *b), _minimal_rotation(a, b), atol=1e-12)


def test_pose_limits_of_one_billionth():
    # a mean reading or a size of exactly 1e-9 counts as none: no turn, no scaling
    t = np.linspace(0.0, 1.0, 20)[:, None]
    gesture = np.array([0.0, 0.3, 0.4]) + 0.2 * np.sin(2 * np.pi * t * [1.0, 2.0, 3.0])
    mean = gesture.mean(axis=0)
    size = np.sqrt(np.mean(np.sum((gesture - mean) ** 2, axis=1)))
    sample_mean = np.array([0.4, 0.0, 0.3])
    means = np.array([sample_mean, [1e-9, 0.0, 0.0]])
    out = match_poses(gesture, means, np.array([1.0, 1.0]))
    assert np.allclose(out[0], _expected_match(gesture, sample_mean, 1.0), atol=1e-12)
    assert np.allclose(out[1], mean + (gesture - mean) / size, atol=1e-12)
    # a sample of size 1e-9 leaves the gesture's size alone
    kept = match_poses(gesture, sample_mean[None], np.array([1e-9]))[0]
    assert np.allclose(kept, gesture @ _minimal_rotation(mean, sample_mean).T, atol=1e-12)
    # a gesture whose mean reading is 1e-9 long is not turned
    flat = np.array([[1e-9, 1.0, 0.0], [1e-9, -1.0, 0.0]])
    for k_means in (sample_mean[None], means, np.array([sample_mean, [0.0, 0.0, 1.0]])):
        assert np.allclose(match_poses(flat, k_means, np.full(len(k_means), 1.0)), flat,
                           atol=1e-12)
    # a gesture whose movement is 1e-9 in size is not scaled
    tiny = np.array([[1e-9, 0.0, 1.0], [-1e-9, 0.0, 1.0]])
    assert np.allclose(match_poses(tiny, np.array([[0.0, 0.0, 1.0]]), np.array([5.0]))[0], tiny,
                       atol=1e-15)


def test_match_poses_with_a_mean_below_one_g_and_an_unturned_sample():
    # the gesture's mean reading is 0.5 g long; one sample has no gravity to turn to
    t = np.linspace(0.0, 1.0, 20)[:, None]
    gesture = np.array([0.0, 0.3, 0.4]) + 0.2 * np.sin(2 * np.pi * t * [1.0, 2.0, 3.0])
    sample_mean = np.array([0.4, 0.0, 0.3])
    out = match_poses(gesture, np.array([sample_mean, np.zeros(3)]), np.array([0.7, 0.7]))
    assert np.allclose(out[0], _expected_match(gesture, sample_mean, 0.7), atol=1e-12)


def test_four_axes_are_only_scaled():
    rng = np.random.default_rng(8)
    gesture = rng.normal(size=(12, 4)) + [0.0, 0.0, 1.0, 0.5]
    mean = gesture.mean(axis=0)
    size = np.sqrt(np.mean(np.sum((gesture - mean) ** 2, axis=1)))
    for K in (1, 2):
        out = match_poses(gesture, rng.normal(size=(K, 4)), np.full(K, 2.0))
        for k in range(K):
            assert np.allclose(out[k], mean + 2.0 * (gesture - mean) / size, atol=1e-12)


def test_trim_edges_of_its_rules():
    # integers come back as floats
    assert trim_still_ends(np.zeros((5, 3), dtype=np.int64)).dtype == np.float64
    assert trim_still_ends(np.zeros((40, 3), dtype=np.int64)).dtype == np.float64
    # the median of the first three readings, not the second lowest of four
    gesture = _spike(40, 15, 15)
    gesture[:4, 2] = [1.05, 1.04, 0.97, 0.95]     # median of three 1.04: sample 3 moves
    assert np.array_equal(trim_still_ends(gesture), gesture[1:32])
    tail = _spike(40, 10, 15)
    tail[-4:, 2] = [0.95, 0.97, 1.04, 1.05]       # median of the last three 1.04: sample 36 moves
    assert np.array_equal(trim_still_ends(tail), tail[8:39])
    # a reading exactly still_g away is still
    edge = _spike(60, 20, 25)
    edge[18, 0] = 0.08
    edge[46, 0] = 0.08
    assert np.array_equal(trim_still_ends(edge), edge[18:47])
    # nothing moves from the press reading, though something does from the release's
    one_sided = np.zeros((40, 3))
    one_sided[10:30, 0], one_sided[30:, 0] = -0.07, 0.07
    assert np.array_equal(trim_still_ends(one_sided), one_sided)
    # a single moving sample, kept with five still ones each side
    single = np.zeros((40, 3))
    single[20, 0] = 0.5
    assert np.array_equal(trim_still_ends(single, keep=5), single[15:26])
    # a quarter of 101 samples is 25 (whole samples): 25 kept is enough
    kept_25 = _spike(101, 40, 21)
    assert np.array_equal(trim_still_ends(kept_25), kept_25[38:63])
