"""1-NN DTW with a Sakoe-Chiba band against a plain double loop."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.recognition.dtw import DTWClassifier, band_width, dtw_distances


def _reference_dtw(a, b, w):
    T = len(a)
    D = np.full((T + 1, T + 1), np.inf)
    D[0, 0] = 0.0
    for i in range(1, T + 1):
        for j in range(max(1, i - w), min(T, i + w) + 1):
            cost = float(((a[i - 1] - b[j - 1]) ** 2).sum())
            D[i, j] = cost + min(D[i - 1, j], D[i, j - 1], D[i - 1, j - 1])
    return np.sqrt(D[T, T])


@pytest.mark.parametrize("window", [0, 2, 5, 1.0])
def test_matches_the_double_loop(window):
    rng = np.random.default_rng(0)
    queries = rng.normal(size=(3, 12, 2))
    references = rng.normal(size=(4, 12, 2))
    distances = dtw_distances(queries, references, window, chunk_cells=300)
    w = band_width(12, window)
    for q in range(3):
        for r in range(4):
            assert distances[q, r] == pytest.approx(_reference_dtw(queries[q], references[r], w))


def test_band_zero_is_euclidean_and_warping_helps():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(2, 20, 3))
    assert dtw_distances(a[None], b[None], 0)[0, 0] == pytest.approx(np.linalg.norm(a - b))
    t = np.linspace(0, 1, 50)
    bump = np.exp(-((t - 0.4) / 0.05) ** 2)[:, None]
    shifted = np.exp(-((t - 0.5) / 0.05) ** 2)[:, None]
    assert dtw_distances(bump[None], bump[None], 0.1)[0, 0] == 0.0
    assert dtw_distances(bump[None], shifted[None], 0.2)[0, 0] < 0.3 * np.linalg.norm(bump - shifted)


def test_classifier_on_variable_lengths():
    t = lambda n: np.linspace(0, 1, n)  # noqa: E731
    train = [np.sin(2 * np.pi * t(40)), np.cos(2 * np.pi * t(55)), t(30)]
    classifier = DTWClassifier(n_frames=32, window=0.1).fit(train, ["sin", "cos", "ramp"])
    tests = [np.sin(2 * np.pi * t(70)) + 0.05, np.cos(2 * np.pi * t(25)), t(90) * 1.1]
    assert list(classifier.predict(tests)) == ["sin", "cos", "ramp"]
    assert classifier.distances(tests).shape == (3, 3)


def test_errors():
    with pytest.raises(ValueError, match="share T"):
        dtw_distances(np.zeros((1, 5, 1)), np.zeros((1, 6, 1)))
    with pytest.raises(ValueError, match="fraction"):
        band_width(10, 1.5)
    with pytest.raises(ValueError, match="not fitted"):
        DTWClassifier().predict([np.zeros(5)])
    with pytest.raises(ValueError, match="labels"):
        DTWClassifier().fit([np.zeros(5)], ["a", "b"])
    with pytest.raises(ValueError, match="different lengths"):
        DTWClassifier(n_frames=None).fit([np.zeros(5), np.zeros(6)], ["a", "b"])


@pytest.mark.parametrize("window", [0, 1, 3, 0.1, 1.0])
def test_matches_dtaidistance(window):
    """dtaidistance (C implementation) as a second, independent oracle.

    Its ``window`` counts the diagonal itself: our band half-width w is its w + 1.
    Both use the squared Euclidean cost per frame and the square root of the total.
    """
    from dtaidistance import dtw_ndim

    rng = np.random.default_rng(3)
    queries = rng.normal(size=(3, 30, 3))
    references = np.cumsum(rng.normal(size=(4, 30, 3)), axis=1)  # random walks: warping matters
    w = band_width(30, window)
    ours = dtw_distances(queries, references, window)
    theirs = np.array([[dtw_ndim.distance(q, r, window=w + 1, use_c=True) for r in references]
                       for q in queries])
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-12)
