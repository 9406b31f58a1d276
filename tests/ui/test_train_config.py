"""The Train panel's settings: with the sliders untouched the recogniser trained is
exactly the named config (n_components=None, every PCA component, stays None)."""

from __future__ import annotations

import pytest

from workbench.ui.app import Workbench


@pytest.fixture
def bench(tmp_path):
    return Workbench(recordings_dir=tmp_path / "recordings", realtime=False)


def test_untouched_sliders_train_exactly_the_named_config(bench):
    from workbench.recognition import recognizer
    from workbench.ui.panels.train import recognizer_options

    train = bench.panel("train")
    assert recognizer.CONFIGS["default"]["n_components"] is None  # what the test is about
    for name in [*recognizer.CONFIGS, "default"]:
        train.config.value = name
        options = recognizer_options(bench.state)
        assert options.pop("recipe") == name
        assert options["n_components"] is None, name
        built = recognizer.GestureRecognizer.from_recipe(name, **options)
        assert built.get_params() == recognizer.GestureRecognizer.from_recipe(name).get_params(), name
    assert bench.state.n_components == 0
    assert bench.panel("features").n_components.value == 0  # the slider shows "0 = all"


def test_a_chosen_number_of_components_reaches_the_recogniser(bench):
    from workbench.ui.panels.train import recognizer_options

    bench.panel("features").n_components.value = 2
    assert recognizer_options(bench.state)["n_components"] == 2
