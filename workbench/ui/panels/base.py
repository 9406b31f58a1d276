"""What every panel shares: a title, a two-line explanation, a lock, a status line.

A panel is a thin view on the ``SessionState``: it reads the traits it needs,
calls the numpy stages, and writes the traits it produces. ``locked_reason()``
says what is still missing before the step can be used (``None`` when ready).
Stages that have not been installed or written yet are looked up with
``stage()``; a panel that needs one shows "not available yet" instead of data.
"""

from __future__ import annotations

import html
import importlib
import traceback

import ipywidgets as widgets
from ipywidgets.widgets.widget_description import DescriptionWidget

from workbench.ui.state import SessionState

__all__ = ["Panel", "stage", "missing_stages"]


def stage(module_name: str):
    """The module ``module_name``, or None when it (or its package) does not exist yet.

    Any other import error (a bug inside an existing module) is raised.
    """
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as error:
        if error.name and (module_name == error.name or module_name.startswith(error.name + ".")):
            return None
        raise


def missing_stages(*module_names: str) -> list[str]:
    return [name for name in module_names if stage(name) is None]


def widen_descriptions(widget) -> None:
    """Let every description be as wide as its text (the default cuts "duration (s)")."""
    children = getattr(widget, "children", ())
    for child in children:
        widen_descriptions(child)
    if isinstance(widget, DescriptionWidget) and len(widget.description or "") > 6 \
            and hasattr(widget.style, "description_width"):
        widget.style.description_width = "initial"


class Panel:
    """Base of the workbench's steps. Subclasses set ``title``, ``explanation``,
    ``requires`` (module names) and implement ``build()`` and ``locked_reason()``."""

    key = ""
    title = ""
    explanation = ""  # two lines: what the step does, and why
    requires: tuple = ()

    def __init__(self, state: SessionState, **options):
        self.state = state
        self.options = options
        self.last_error: BaseException | None = None
        self.status = widgets.HTML("")
        heading = widgets.HTML(f"<h3 style='margin:4px 0'>{html.escape(self.title)}</h3>"
                               f"<div style='font-size:15px;color:#444'>{self.explanation}</div>")
        self.lock_note = widgets.HTML("")
        missing = missing_stages(*self.requires)
        if missing:
            self.body = widgets.HTML(
                "<p style='font-size:15px;color:#a61e4d'><b>Not available yet:</b> this step needs "
                + ", ".join(f"<code>{html.escape(m)}</code>" for m in missing)
                + ", which is not part of this installation yet.</p>")
            self.available = False
        else:
            self.body = widgets.VBox(self.build())
            widen_descriptions(self.body)
            self.available = True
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
        reason = self.locked_reason() if self.available else None
        self.lock_note.value = ("" if reason is None else
                                f"<p style='font-size:15px;color:#e67700'>Locked: {html.escape(reason)}</p>")
        if self.available:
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

    def say(self, message: str, colour: str = "#2b8a3e"):
        self.status.value = f"<span style='font-size:15px;color:{colour}'>{html.escape(message)}</span>"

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
