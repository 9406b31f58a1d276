"""What every panel shares: a title, a two-line explanation, a lock, a status line.

A panel is a thin view on the ``SessionState``: it reads the traits it needs,
calls the numpy stages, and writes the traits it produces. ``locked_reason()``
says what is still missing before the step can be used (``None`` when ready).
"""

from __future__ import annotations

import html
import traceback

import ipywidgets as widgets
from ipywidgets.widgets.widget_description import DescriptionWidget

from workbench.ui.state import SessionState

__all__ = ["Panel", "widen_descriptions"]


def widen_descriptions(widget) -> None:
    """Let every description be as wide as its text (the default cuts "duration (s)")."""
    children = getattr(widget, "children", ())
    for child in children:
        widen_descriptions(child)
    if isinstance(widget, DescriptionWidget) and len(widget.description or "") > 6 \
            and hasattr(widget.style, "description_width"):
        widget.style.description_width = "initial"


class Panel:
    """Base of the workbench's steps. Subclasses set ``title`` and ``explanation``
    and implement ``build()`` and ``locked_reason()``."""

    key = ""
    title = ""
    explanation = ""  # two lines: what the step does, and why

    def __init__(self, state: SessionState, **options):
        self.state = state
        self.options = options
        self.last_error: BaseException | None = None
        self.status = widgets.HTML("")
        # Tight lines: at 1280 x 800 the step's 3D view must fit under its heading.
        heading = widgets.HTML(f"<h3 style='margin:2px 0 4px'>{html.escape(self.title)}</h3>"
                               f"<div style='font-size:15px;color:#444;line-height:1.35'>"
                               f"{self.explanation}</div>")
        self.lock_note = widgets.HTML("")
        self.body = widgets.VBox(self.build())
        widen_descriptions(self.body)
        self.widget = widgets.VBox([heading, self.lock_note, self.status, self.body],
                                   layout={"padding": "6px"})
        self.refresh_lock()

    #: Whether the step is on screen. The app clears it for the steps it does not
    #: show: their updates (``when_shown``) wait until the step is shown, so a
    #: change sends nothing to views nobody sees (a panel used alone is shown).
    shown = True

    def when_shown(self, action, *args):
        """Run ``action(*args)`` now if the step is shown, else once it is (only
        the latest arguments of each action are kept)."""
        if self.shown:
            return self.run(action, *args)
        pending = self.__dict__.setdefault("_pending", {})
        pending.pop(action, None)
        pending[action] = args
        return None

    def set_shown(self, shown: bool) -> None:
        """The app shows or hides the step; shown, the updates it missed run (in order)."""
        self.shown = bool(shown)
        if self.shown:
            self.flush()

    def flush(self) -> None:
        """Run the updates that wait for the step to be shown (for example before
        its views go into an exported page)."""
        pending, self._pending = self.__dict__.get("_pending", {}), {}
        for action, args in pending.items():
            self.run(action, *args)

    # -- to override --------------------------------------------------------------
    def build(self) -> list:
        return []

    def locked_reason(self) -> str | None:
        return None

    # -- helpers ------------------------------------------------------------------
    def refresh_lock(self) -> str | None:
        if not hasattr(self, "widget"):  # still being built
            return None
        reason = self.locked_reason()
        self.lock_note.value = ("" if reason is None else
                                f"<p style='font-size:15px;color:#e67700'>Locked: {html.escape(reason)}</p>")
        self.body.layout.display = "none" if reason else None
        return reason

    def bound(self, name: str, widget):
        """``widget`` showing and setting the session trait ``name`` (two-way link)."""
        if hasattr(widget, "max") and not isinstance(widget, widgets.FloatLogSlider):
            # A slider clamps what it is given and the link would write the clamped
            # value back: widen the slider first (this observer runs before the link's).
            def widen(change):
                widget.max = max(widget.max, change["new"])
                widget.min = min(widget.min, change["new"])

            widen({"new": getattr(self.state, name)})
            self.state.observe(widen, name)
        widget.value = getattr(self.state, name)
        widgets.link((widget, "value"), (self.state, name))
        return widget

    def say(self, message: str, color: str = "#2b8a3e"):
        self.status.value = f"<span style='font-size:15px;color:{color}'>{html.escape(message)}</span>"

    def run(self, action, *args, **kwargs):
        """Call ``action``; on an error show it in the status line, keep it in
        ``last_error`` and raise it again (nothing is swallowed)."""
        self.last_error = None
        try:
            return action(*args, **kwargs)
        except Exception as error:  # shown, then re-raised
            self.last_error = error
            self.status.value = ("<pre style='color:#c92a2a;font-size:14px;white-space:pre-wrap'>"
                                 + html.escape(f"{type(error).__name__}: {error}") + "</pre>")
            traceback.print_exc()
            raise
