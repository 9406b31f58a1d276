"""The Exaggerate panel shows what is loaded and fits its width: the clip
dropdown names the loaded clip, the plot titles fit their figures, and the 3D
view has one set of play controls."""

from __future__ import annotations

import shutil

import pytest

from workbench.ui.app import Workbench, default_sample_data

CLIPS = default_sample_data() / "clips"


@pytest.fixture
def panel(tmp_path):
    panel = Workbench(recordings_dir=tmp_path / "recordings", realtime=False).panel("exaggerate")
    panel.set_shown(True)  # as when its step is opened: it draws what it computes
    return panel


def _label(dropdown):
    return dict((value, label) for label, value in dropdown.options).get(dropdown.value)


def test_the_clip_dropdown_shows_the_loaded_clip(panel, tmp_path):
    assert panel.clip_choice.value is None  # nothing loaded, nothing shown
    panel.path.value = str(CLIPS / "wave.bvh")
    panel.load_button.click()
    assert panel.last_error is None
    assert _label(panel.clip_choice) == "wave"
    panel.clip_choice.value = str(CLIPS / "walk.bvh")  # choosing one loads it
    assert panel.state.clip.n_frames != 0 and _label(panel.clip_choice) == "walk"
    assert "walk.bvh" in panel.state.clip.source
    mine = shutil.copy(CLIPS / "kick.bvh", tmp_path / "my_kick.bvh")
    panel.load(str(mine))  # a file of the user's joins the options
    assert _label(panel.clip_choice) == "my_kick (file)"
    assert panel.state.clip.source == str(mine)


def _pixels(value: str) -> float:
    return float(str(value).removesuffix("px"))


def test_the_plot_titles_fit_and_the_row_fits_a_notebook_cell(panel):
    from workbench.ui.plots import FONT

    panel.load(str(CLIPS / "wave.bvh"))
    assert panel.last_error is None
    title_px = _pixels(FONT["title"]["font-size"])
    for figure in (panel.factor_figure, panel.speed_figure):
        margin = figure.fig_margin
        plot_width = _pixels(figure.layout.width) - margin["left"] - margin["right"]
        # a generous 0.6 em per character of the sans-serif title font
        assert len(figure.title) * 0.6 * title_px <= plot_width, figure.title
    from workbench.ui.panels.exaggerate import CONTROLS_WIDTH
    from workbench.ui.plots import LEGEND_WIDTH

    # A class-sized view (at least 640 x 480) with the order's controls beside it
    # in a ~1100 px cell (1280 px screen, side bar closed); each plot with its
    # legend in half of it.
    assert (panel.view.stage.renderer.width, panel.view.stage.renderer.height) >= (640, 480)
    assert _pixels(panel.view.stage.renderer.width) + _pixels(CONTROLS_WIDTH) <= 1100
    assert _pixels(panel.factor_figure.layout.width) + LEGEND_WIDTH <= 640
    assert "relative to the group's root" in panel.plot_note.value  # the detail left the title


def _shown(widget):
    """Every widget displayed under ``widget`` (through the boxes' children)."""
    yield widget
    for child in getattr(widget, "children", ()) or ():
        yield from _shown(child)


def test_one_set_of_play_controls_under_the_3d_view(panel):
    import ipywidgets as widgets
    import pythreejs as three

    panel.load(str(CLIPS / "wave.bvh"))
    shown = list(_shown(panel.widget))
    actions = [w for w in shown if isinstance(w, three.AnimationAction)]
    buttons = [w.description for w in shown if isinstance(w, widgets.Button)]
    assert actions == []  # not the action's own buttons as well
    assert sum("Play" in b for b in buttons) == 1 and sum("Pause" in b for b in buttons) == 1
    assert panel.view.scrub in shown
    # the page without a kernel gets the action's own buttons instead
    page = list(_shown(panel.view.page_widget))
    assert panel.view.stage.action in page
    assert not any(isinstance(w, widgets.Button) for w in page) and panel.view.scrub not in page
