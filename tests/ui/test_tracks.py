"""Arrays -> keyframe tracks for the 3D views (pure numpy)."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.ui.tracks import (bone_pairs, keyframe_indices, morph_weight_tracks,
                                 quaternions_from_y, skeleton_tracks, track_bytes, transform_tracks)


def _rotate(q, v):
    """Rotate v (3,) by unit quaternion q (x, y, z, w)."""
    u, w = q[:3], q[3]
    return v + 2 * np.cross(u, np.cross(u, v) + w * v)


def test_quaternions_turn_y_onto_each_direction():
    rng = np.random.default_rng(1)
    directions = np.vstack([rng.normal(size=(50, 3)), [[0, -2, 0], [0, 3, 0], [1e-3, -1, 0]]])
    q = quaternions_from_y(directions)
    assert q.shape == (53, 4)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    for qi, d in zip(q, directions):
        np.testing.assert_allclose(_rotate(qi, np.array([0.0, 1.0, 0.0])), d / np.linalg.norm(d), atol=1e-6)
    np.testing.assert_allclose(quaternions_from_y([0.0, 0.0, 0.0]), [0, 0, 0, 1])


def test_keyframes_thin_to_max_fps_and_keep_the_last_frame():
    np.testing.assert_array_equal(keyframe_indices(10, 1 / 30, None), np.arange(10))
    kept = keyframe_indices(121, 1 / 120, 30.0)
    assert kept[0] == 0 and kept[-1] == 120 and np.all(np.diff(kept) == 4)
    assert keyframe_indices(7, 1 / 120, 30.0).tolist() == [0, 4, 6]
    with pytest.raises(ValueError, match="frame_time"):
        keyframe_indices(5, 0.0)


def test_skeleton_tracks_place_joints_and_bones():
    rng = np.random.default_rng(2)
    parents = np.array([-1, 0, 1, 1])
    positions = rng.normal(size=(9, 4, 3))
    out = skeleton_tracks(positions, 0.1, parents, prefix="x", max_fps=None)
    assert bone_pairs(parents).tolist() == [[0, 1], [1, 2], [1, 3]]
    assert out["joints"] == ["xj0", "xj1", "xj2", "xj3"]
    assert [b[0] for b in out["bones"]] == ["xb1", "xb2", "xb3"]
    names = [t["name"] for t in out["tracks"]]
    assert names[:4] == ["xj0.position", "xj1.position", "xj2.position", "xj3.position"]
    assert names[4:7] == ["xb1.position", "xb1.quaternion", "xb1.scale"]
    assert out["duration"] == pytest.approx(0.8)
    tracks = {t["name"]: t for t in out["tracks"]}
    assert tracks["xj2.position"]["values"].dtype == np.float32
    np.testing.assert_allclose(tracks["xj2.position"]["values"].reshape(9, 3), positions[:, 2], rtol=1e-6)
    # The bone to point 3 starts at point 1 and, turned and stretched, ends at point 3.
    q = tracks["xb3.quaternion"]["values"].reshape(9, 4).astype(np.float64)
    scale = tracks["xb3.scale"]["values"].reshape(9, 3)
    start = tracks["xb3.position"]["values"].reshape(9, 3)
    for k in range(9):
        end = start[k] + _rotate(q[k], np.array([0.0, scale[k, 1], 0.0]))
        np.testing.assert_allclose(end, positions[k, 3], atol=1e-5)
    assert track_bytes(out["tracks"]) == sum(4 * (9 + 9 * w) for w in [3] * 4 + [3, 4, 3] * 3)


def test_skeleton_tracks_reject_bad_shapes():
    with pytest.raises(ValueError, match=r"\(F, P, 3\)"):
        skeleton_tracks(np.zeros((4, 3)), 0.1, [-1, 0, 1])
    with pytest.raises(ValueError, match="parents"):
        skeleton_tracks(np.zeros((4, 3, 3)), 0.1, [-1, 0])


def test_morph_and_transform_tracks():
    times = np.linspace(0, 1, 5)
    weights = np.stack([np.linspace(0, 1, 5), np.linspace(1, 0, 5)], axis=1)
    tracks = morph_weight_tracks("seg", times, weights)
    assert [t["name"] for t in tracks] == ["seg.morphTargetInfluences[0]", "seg.morphTargetInfluences[1]"]
    np.testing.assert_allclose(tracks[1]["values"], weights[:, 1])
    pair = transform_tracks("seg", times, np.zeros((5, 3)), np.tile([0, 0, 0, 1.0], (5, 1)))
    assert [t["kind"] for t in pair] == ["vector", "quaternion"]
    with pytest.raises(ValueError, match="seg"):
        transform_tracks("seg", times, np.zeros((4, 3)), np.zeros((5, 4)))
    with pytest.raises(ValueError, match="weights"):
        morph_weight_tracks("seg", times, np.zeros(5))


def test_look_at_quaternion_points_the_camera_minus_z_at_the_target():
    from workbench.ui.tracks import look_at_quaternion

    position, target = np.array([1.0, 2.0, 3.0]), np.array([0.0, 1.0, 0.0])
    q = look_at_quaternion(position, target)
    forward = _rotate(q, np.array([0.0, 0.0, -1.0]))
    np.testing.assert_allclose(forward, (target - position) / np.linalg.norm(target - position), atol=1e-9)
    assert _rotate(q, np.array([0.0, 1.0, 0.0]))[1] > 0  # picture stays upright
    top = look_at_quaternion([0.0, 5.0, 0.0], [0.0, 0.0, 0.0])  # straight down
    np.testing.assert_allclose(_rotate(top, np.array([0.0, 0.0, -1.0])), [0, -1, 0], atol=1e-9)
    with pytest.raises(ValueError, match="target"):
        look_at_quaternion(target, target)
