"""The workbench app: the panels in the paper's order around one SessionState.

``Workbench()`` displays itself in JupyterLab (``_ipython_display_``) or through
``.widget``. The step bar and Next/Back move between panels; a step unlocks
once its inputs exist in the session (for example Train needs two gestures).
"""

from __future__ import annotations

from pathlib import Path

import ipywidgets as widgets

from workbench.resources import sample_data
from workbench.storage import default_recordings_dir
from workbench.ui import plots
from workbench.ui.graphics import GraphicsProbe
from workbench.ui.panels.augment import AugmentPanel
from workbench.ui.panels.camera import CameraPanel
from workbench.ui.panels.exaggerate import ExaggeratePanel
from workbench.ui.panels.features import FeaturesPanel
from workbench.ui.panels.live import LivePanel
from workbench.ui.panels.mesh import MeshPanel
from workbench.ui.panels.recognize import RecognizePanel
from workbench.ui.panels.record import RecordPanel
from workbench.ui.panels.train import TrainPanel
from workbench.ui.state import SessionState

__all__ = ["Workbench", "PANELS", "default_sample_data", "default_recordings_dir"]

PLAIN_TEXT = ("The cartoon-motion workbench: run this cell (or the whole notebook) to use it; "
              "a notebook opened from disk shows its stored app once it is trusted "
              "(the command palette: Trust Notebook).")

PANELS = (RecordPanel, AugmentPanel, FeaturesPanel, TrainPanel, RecognizePanel, ExaggeratePanel,
          MeshPanel, CameraPanel, LivePanel)
#: the session traits the steps' ``locked_reason`` read
LOCKING_TRAITS = ["vocabulary", "recognizer", "clip", "result"]


# The bundled sample data (the same function as workbench.resources.sample_data).
default_sample_data = sample_data


def step_label(title: str) -> str:
    """The step button's text: the first word of the panel's title ("6. Exaggerate a motion" -> "Exaggerate")."""
    words = title.split(". ", 1)[-1].split()
    return words[0].rstrip(",") if words else title


class Workbench:
    """The guided workbench.

    Parameters
    ----------
    state : SessionState, optional
        Share a session (a new one by default).
    recordings_dir : path, optional
        Where recordings (and the trained recognizer) are saved the moment they end;
        default ``$WORKBENCH_RECORDINGS``, else ``recordings`` in the user's data folder
        (``workbench.storage.default_recordings_dir``, through platformdirs): they
        persist across kernel restarts and stay out of the directory the notebook runs
        in. A file there that cannot be read does not stop the app: it is renamed
        ``*.damaged`` and the step's status line names it.
    sample_data : path, optional
        The bundled gestures and clips (default: ``workbench.resources.sample_data()``).
    realtime : bool
        Replayed files play at their own rate (False: as fast as possible).
    """

    def __init__(self, state: SessionState | None = None, *, recordings_dir=None, sample_data=None,
                 realtime: bool = True):
        self.state = state if state is not None else SessionState()
        options = {"recordings_dir": recordings_dir, "sample_data": Path(sample_data or default_sample_data()),
                   "realtime": realtime}
        self.panels = [panel(self.state, **options) for panel in PANELS]
        camera, mesh = self.panel("camera"), self.panel("mesh")
        # The exported page shows the deformed character too (its view without
        # the zoom buttons, which need a kernel), drawn even if its step was not opened.
        camera.page_views.append(mesh.deformed_view.page_widget)
        camera.before_page.append(mesh.flush)
        # A recording replayed from the record step's list is recognised again.
        self.panel("record").recordings_list.on_replay.append(self.panel("recognize").recognize_again)
        # One word per step (the first of its title) keeps the step bar on one row
        # at 1280 px, so the step's 3D view stays on screen; the tooltip has the title.
        self.step_buttons = [widgets.Button(description=step_label(p.title), layout={"width": "auto"})
                             for p in self.panels]
        for index, button in enumerate(self.step_buttons):
            button.on_click(lambda _, index=index: self.go(index))
        self.stack = widgets.Stack([p.widget for p in self.panels], selected_index=0)
        for index, panel in enumerate(self.panels):  # hidden steps update once shown
            panel.set_shown(index == 0)
        self.back_button = widgets.Button(description="Back", icon="arrow-left")
        self.next_button = widgets.Button(description="Next", icon="arrow-right", button_style="primary")
        self.back_button.on_click(lambda _: self.go(self.index - 1))
        self.next_button.on_click(lambda _: self.go(self.index + 1))
        # The page says which renderer draws WebGL: views drawn in software skip multisampling.
        self.graphics = GraphicsProbe()
        self.widget = widgets.VBox([
            widgets.HTML(plots.STYLE), self.graphics,  # the notebook's own heading names the workbench
            widgets.HBox(self.step_buttons, layout={"flex_flow": "row wrap"}),
            self.stack, widgets.HBox([self.back_button, self.next_button])])
        # Only these session traits lock or unlock a step (see each panel's
        # ``locked_reason``): an order change (B, start, ...) does not run this.
        self.state.observe(lambda _: self.refresh(), LOCKING_TRAITS)
        self.refresh()

    @property
    def index(self) -> int:
        return int(self.stack.selected_index or 0)

    def panel(self, key: str):
        for panel in self.panels:
            if panel.key == key:
                return panel
        raise KeyError(f"no panel {key!r}; the panels are {[p.key for p in self.panels]}")

    def go(self, index: int) -> bool:
        """Show step ``index`` if it exists and is unlocked; return whether it moved."""
        if not 0 <= index < len(self.panels) or self.panels[index].refresh_lock() is not None:
            return False
        self.panels[self.index].set_shown(False)
        self.stack.selected_index = index
        self.panels[index].set_shown(True)
        self.refresh()
        return True

    def refresh(self):
        for index, (panel, button) in enumerate(zip(self.panels, self.step_buttons)):
            locked = panel.refresh_lock() is not None
            button.disabled = locked
            button.button_style = "info" if index == self.index else ""
            button.tooltip = panel.lock_note.value and "locked" or panel.title
        self.back_button.disabled = self.index == 0
        following = self.index + 1
        self.next_button.disabled = (following >= len(self.panels)
                                     or self.panels[following].refresh_lock() is not None)

    def _ipython_display_(self):
        from IPython.display import display

        # The text a notebook shows where the app cannot be drawn (a viewer without
        # widgets, or JupyterLab before the notebook is trusted or run): what to do,
        # not the widget's repr.
        bundle = self.widget._repr_mimebundle_()
        bundle["text/plain"] = PLAIN_TEXT
        display(bundle, raw=True)
