"""Noise augmentation at a per-axis SNR, and the optional augmentations."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.recognition.augment import (augment, noise_scale, rotate, scale_amplitude,
                                           time_warp)


def _gesture(n=400):
    t = np.linspace(0.0, 1.0, n)
    return np.stack([np.sin(2 * np.pi * t), 3.0 * np.cos(2 * np.pi * t), np.full(n, 0.5)], axis=1)


@pytest.mark.parametrize("kind", ["gaussian", "uniform"])
@pytest.mark.parametrize("snr", [1.0, 4.0, 10.0])
def test_noise_variance_matches_snr_per_axis(kind, snr):
    gesture = _gesture()
    copies = augment(gesture, 200, snr, kind=kind, seed=1)
    assert copies.shape == (200, 400, 3)
    noise = copies - gesture
    measured = noise.reshape(-1, 3).var(axis=0)
    expected = gesture.var(axis=0) / snr
    np.testing.assert_allclose(measured[:2], expected[:2], rtol=0.03)
    # A constant axis has no variance, so it gets no noise at all.
    assert np.all(noise[..., 2] == 0.0)


def test_uniform_noise_is_bounded_by_its_half_width():
    gesture = _gesture()
    w = noise_scale(gesture, 4.0, "uniform")
    np.testing.assert_allclose(w, np.sqrt(3 * gesture.var(axis=0) / 4.0))
    noise = augment(gesture, 50, 4.0, kind="uniform", seed=0) - gesture
    assert np.all(np.abs(noise) <= w + 1e-12)
    assert np.all(np.abs(noise).reshape(-1, 3).max(axis=0)[:2] > 0.95 * w[:2])


def test_seeded_and_different_between_seeds():
    gesture = _gesture(50)
    a = augment(gesture, 5, 4.0, seed=7)
    np.testing.assert_array_equal(a, augment(gesture, 5, 4.0, seed=7))
    assert not np.allclose(a, augment(gesture, 5, 4.0, seed=8))
    assert not np.allclose(a[0], a[1])


def test_one_axis_and_none_kind():
    gesture = np.sin(np.linspace(0, 3, 30))
    assert augment(gesture, 3, 2.0).shape == (3, 30, 1)
    np.testing.assert_array_equal(augment(gesture, 2, 2.0, kind="none")[1, :, 0], gesture)


def test_time_warp_keeps_ends_and_order():
    rng = np.random.default_rng(0)
    ramp = np.linspace(0.0, 1.0, 100)[:, None]
    warped = time_warp(ramp, 0.5, rng)
    assert warped.shape == (100, 1)
    assert warped[0, 0] == 0.0 and warped[-1, 0] == pytest.approx(1.0)
    assert np.all(np.diff(warped[:, 0]) > 0)
    assert not np.allclose(warped, ramp)
    with pytest.raises(ValueError, match="strength"):
        time_warp(ramp, 1.5, rng)


def test_rotation_keeps_norms_and_is_small():
    rng = np.random.default_rng(0)
    gesture = _gesture(60)
    rotated = rotate(gesture, 10.0, rng)
    np.testing.assert_allclose(np.linalg.norm(rotated, axis=1), np.linalg.norm(gesture, axis=1))
    cosine = (rotated * gesture).sum(axis=1) / np.linalg.norm(gesture, axis=1) ** 2
    assert np.all(cosine >= np.cos(np.deg2rad(10.0)) - 1e-9)
    assert rotate(gesture[:, :2], 5.0, rng).shape == (60, 2)
    with pytest.raises(ValueError, match="2 or 3 axes"):
        rotate(gesture[:, :1], 5.0, rng)


def test_amplitude_scales_about_the_mean():
    rng = np.random.default_rng(0)
    gesture = _gesture(60)
    scaled = scale_amplitude(gesture, 0.3, rng)
    np.testing.assert_allclose(scaled.mean(axis=0), gesture.mean(axis=0), atol=1e-12)
    ratio = scaled[:, 1].std() / gesture[:, 1].std()
    assert 0.7 <= ratio <= 1.3 and ratio != pytest.approx(1.0)


def test_combined_augmentations_are_seeded():
    gesture = _gesture(80)
    kwargs = dict(time_warp_strength=0.3, rotation_deg=8.0, amplitude=0.2)
    a = augment(gesture, 4, 5.0, seed=3, **kwargs)
    np.testing.assert_array_equal(a, augment(gesture, 4, 5.0, seed=3, **kwargs))
    assert a.shape == (4, 80, 3)


def test_bad_arguments():
    with pytest.raises(ValueError, match="snr"):
        augment(_gesture(10), 3, 0.0)
    with pytest.raises(ValueError, match="noise kind"):
        augment(_gesture(10), 3, 2.0, kind="pink")
    with pytest.raises(ValueError, match="n_copies"):
        augment(_gesture(10), 0, 2.0)
    with pytest.raises(ValueError, match="NaN"):
        augment(np.full((5, 3), np.nan), 2, 2.0)
