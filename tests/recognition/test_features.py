"""Cubic-spline resampling and the PCA feature pipeline."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from sklearn.decomposition import PCA

from workbench.recognition.features import FeaturePipeline, resample, resample_many


def test_cubic_spline_is_exact_on_a_cubic():
    u = np.linspace(0.0, 1.0, 9)
    cubic = lambda x: 2 * x ** 3 - x ** 2 + 0.5 * x - 1  # noqa: E731
    out = resample(np.stack([cubic(u), -cubic(u)], axis=1), 40)
    target = np.linspace(0.0, 1.0, 40)
    assert out.shape == (40, 2)
    np.testing.assert_allclose(out[:, 0], cubic(target), atol=1e-12)
    np.testing.assert_allclose(out[:, 1], -cubic(target), atol=1e-12)
    # A straight line through the samples would not be exact: the spline is used.
    assert not np.allclose(np.interp(target, u, cubic(u)), cubic(target), atol=1e-4)


def test_short_gestures():
    np.testing.assert_allclose(resample(np.array([[0.0], [1.0]]), 5)[:, 0],
                               [0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_array_equal(resample(np.array([[2.0, 3.0]]), 4), [[2.0, 3.0]] * 4)
    assert resample(np.arange(3.0), 7).shape == (7, 1)
    with pytest.raises(ValueError, match="at least one sample"):
        resample(np.zeros((0, 3)), 10)
    with pytest.raises(ValueError, match="NaN"):
        resample(np.array([1.0, np.nan, 2.0, 3.0]), 10)


def test_resample_many_stacks_different_lengths():
    out = resample_many([np.zeros((10, 3)), np.ones((55, 3))], 32)
    assert out.shape == (2, 32, 3)


def _gestures(n=12, d=3, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.normal(size=(rng.integers(20, 60), d)).cumsum(axis=0) for _ in range(n)]


def test_pca_matches_scikit_learn():
    gestures = _gestures()
    pipeline = FeaturePipeline(n_frames=30, n_components=2).fit(gestures)
    frames = resample_many(gestures, 30).reshape(-1, 3)
    reference = PCA(n_components=2, svd_solver="full").fit(frames)
    features = pipeline.transform(gestures)
    assert features.shape == (12, 30, 2)
    np.testing.assert_allclose(features.reshape(-1, 2), reference.transform(frames), atol=1e-10)
    np.testing.assert_allclose(pipeline.explained_variance_ratio_,
                               reference.explained_variance_ratio_)
    np.testing.assert_allclose(pipeline.fit_transform(gestures), features)


def test_one_feature_works():
    rng = np.random.default_rng(1)
    gestures = [rng.normal(size=(int(n), 1)) for n in rng.integers(2, 80, size=10)]
    for options in ({}, {"normalize": "zscore", "standardize": True}, {"derivatives": True}):
        pipeline = FeaturePipeline(n_frames=20, **options).fit(gestures)
        out = pipeline.transform(gestures[0])
        assert out.shape[:2] == (1, 20)
        assert out.shape[2] == (2 if options.get("derivatives") else 1)
        assert np.all(np.isfinite(out))


def test_normalisations_and_derivatives():
    gestures = _gestures()
    shifted = [g + 5.0 for g in gestures]
    a = FeaturePipeline(20, normalize="mean").fit(gestures)
    np.testing.assert_allclose(a.transform(shifted), a.transform(gestures), atol=1e-9)
    b = FeaturePipeline(20, normalize="zscore").fit(gestures)
    np.testing.assert_allclose(b.transform([3.0 * g for g in gestures]), b.transform(gestures),
                               atol=1e-9)
    d = FeaturePipeline(20, normalize="rms").fit(gestures)
    about_mean = [g.mean(axis=0) + 2.5 * (g - g.mean(axis=0)) for g in gestures]
    np.testing.assert_allclose(d.transform(about_mean), d.transform(gestures), atol=1e-9)
    assert not np.allclose(d.transform(shifted), d.transform(gestures))  # offsets are kept
    c = FeaturePipeline(20, derivatives=True, standardize=True).fit(gestures)
    assert c.transform(gestures).shape == (12, 20, 6)
    with pytest.raises(ValueError, match="normalize"):
        FeaturePipeline(20, normalize="minmax").fit(gestures)


def test_constant_gestures_do_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pipeline = FeaturePipeline(10, standardize=True, normalize="zscore").fit([np.ones((5, 3))] * 3)
        assert np.all(np.isfinite(pipeline.transform([np.ones((7, 3))])))


def test_state_round_trip():
    gestures = _gestures()
    pipeline = FeaturePipeline(25, 2, standardize=True, normalize="mean", derivatives=True).fit(gestures)
    copy = FeaturePipeline.from_state(pipeline.get_state())
    np.testing.assert_array_equal(copy.transform(gestures), pipeline.transform(gestures))
    state = pipeline.get_state()
    state["pca_mean"] = np.zeros(2)
    with pytest.raises(ValueError, match="pca_mean"):
        FeaturePipeline.from_state(state)


def test_errors():
    with pytest.raises(ValueError, match="not fitted"):
        FeaturePipeline().transform(_gestures(2))
    with pytest.raises(ValueError, match="n_components"):
        FeaturePipeline(10, n_components=5).fit(_gestures(3))
    pipeline = FeaturePipeline(10).fit(_gestures(3))
    with pytest.raises(ValueError, match="fitted on 3"):
        pipeline.transform(_gestures(2, d=2))
