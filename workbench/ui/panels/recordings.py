"""The session's recordings as a list, as in Teachable Machine: each one seen,
replayed, relabelled or deleted.

Each row shows the recording's three axes (``workbench.ui.thumbnails``), its
label, length and file, and four actions:

- Replay draws it in the record step's live plot and tells the listeners in
  ``on_replay`` (the app makes the Recognize step recognise it again);
- Relabel gives it the label typed or chosen beside the button, checked by the
  label rule, the file renamed through ``workbench.capture.io.relabel_recording``
  (the new file complete before the old one goes);
- Delete asks first, then removes that one file (``io.delete_recording``, which
  refuses anything but a recording file of the session's folder).

The rows are rebuilt when ``state.recordings`` changes, newest first, at most
``MAX_ROWS`` of them (a long session lists its latest; the rest stay on disk).
"""

from __future__ import annotations

import html
from pathlib import Path

import ipywidgets as widgets

from workbench import storage
from workbench.capture import io as capture_io
from workbench.ui import plots
from workbench.ui.thumbnails import sparkline_svg

__all__ = ["RecordingsList", "MAX_ROWS"]

MAX_ROWS = 20


class RecordingsList:
    """Rows of the session's recordings with Replay, Relabel and Delete.

    ``panel`` is the record step: its state, status line (``say``, ``run``) and
    live plot (``live_lines``) are used.
    """

    def __init__(self, panel):
        self.panel = panel
        self.state = panel.state
        # Callables taking the Recording replayed; a text they return joins the status line.
        self.on_replay: list = []
        self.pending_delete = None
        self.confirm_text = widgets.HTML("")
        self.confirm_yes = widgets.Button(description="Delete", icon="trash", button_style="danger")
        self.confirm_no = widgets.Button(description="Keep it")
        self.confirm_yes.on_click(lambda _: panel.run(self.confirm_delete))
        self.confirm_no.on_click(lambda _: self.cancel_delete())
        self.confirm = widgets.HBox([self.confirm_text, self.confirm_yes, self.confirm_no],
                                    layout={"display": "none", "align_items": "center"})
        self.rows = widgets.VBox([], layout={"max_height": "340px", "overflow_y": "auto"})
        self.heading = widgets.HTML("")
        self.widget = widgets.VBox([self.heading, self.confirm, self.rows])
        self.state.observe(lambda _: self.refresh(), "recordings")
        self.refresh()

    # -- what a row does ------------------------------------------------------------
    def path_of(self, recording) -> Path | None:
        paths = self.state.saved_paths()
        for kept, path in zip(self.state.recordings, paths):
            if kept is recording:
                return None if path is None else Path(path)
        raise ValueError("that recording is no longer in this session")

    def replay(self, recording):
        """Draw ``recording`` in the live plot and hand it to the ``on_replay`` listeners."""
        plots.set_lines(self.panel.live_lines, recording.t, recording.accel.T)
        notes = [note for note in (listener(recording) for listener in self.on_replay) if note]
        self.panel.say(f"Replayed {self._name(recording)} ({recording.n_samples} samples, "
                       f"{recording.duration:.2f} s)" + "".join(f"; {note}" for note in notes), "#1864ab")
        return recording

    def relabel(self, recording, label: str):
        """Give ``recording`` the label ``label`` (file renamed, vocabulary updated)."""
        label = storage.check_label(str(label).strip(), "new label")
        if label == recording.label:
            self.panel.say(f"{self._name(recording)} is already labelled \u201c{label}\u201d", "#1864ab")
            return recording
        path = self.path_of(recording)
        if path is None:
            new, new_path = recording.with_label(label), None
        else:
            new, new_path = capture_io.relabel_recording(path, label, self.state.recordings_dir)
        old_label = recording.label
        self.state.replace_recording(recording, new, new_path)
        self.panel.say(f"Relabelled {old_label} -> {label}"
                       + (f": the file is now {new_path.name}" if new_path else "")
                       + "; train again to use it.")
        return new

    def ask_delete(self, recording):
        """Show the confirmation for deleting ``recording`` (nothing is deleted yet)."""
        self.pending_delete = recording
        self.confirm_text.value = (f"<span style='font-size:15px;color:#c92a2a'>Delete "
                                   f"{html.escape(self._name(recording))}? Its file goes; "
                                   "this cannot be undone.</span>")
        self.confirm.layout.display = None

    def cancel_delete(self):
        self.pending_delete = None
        self.confirm.layout.display = "none"

    def confirm_delete(self):
        """Delete the recording the confirmation names: its file, then its place in the session."""
        recording = self.pending_delete
        if recording is None:
            raise ValueError("no recording is waiting to be deleted")
        self.cancel_delete()
        path = self.path_of(recording)
        if path is not None:
            capture_io.delete_recording(path, self.state.recordings_dir)
        self.state.remove_recording(recording)
        self.panel.say(f"Deleted {self._name(recording, path)}; train again to leave it out.")
        return path

    # -- the rows -----------------------------------------------------------------
    def _name(self, recording, path=None) -> str:
        try:
            path = path or self.path_of(recording)
        except ValueError:
            path = None
        return path.name if path is not None else f"the unsaved {recording.label} recording"

    def refresh(self):
        recordings = list(self.state.recordings)
        paths = self.state.saved_paths()
        shown = list(zip(recordings, paths))[::-1][:MAX_ROWS]
        old = list(self.rows.children)
        self.row_widgets = [self._row(recording, path) for recording, path in shown]
        self.rows.children = [row["box"] for row in self.row_widgets]
        for box in old:
            for child in box.children:
                child.close()
            box.close()
        hidden = len(recordings) - len(shown)
        self.heading.value = (
            f"<b style='font-size:15px'>Your recordings ({len(recordings)}, newest first"
            + (f"; the {hidden} oldest are not listed" if hidden else "") + ")</b>"
            if recordings else "<i style='font-size:15px'>No recording of yours yet.</i>")
        if self.pending_delete is not None and not any(r is self.pending_delete for r in recordings):
            self.cancel_delete()

    def _row(self, recording, path) -> dict:
        name = Path(path).name if path else "not saved"
        picture = widgets.HTML(sparkline_svg(recording.t, recording.accel, title=name))
        info = widgets.HTML(
            f"<div style='font-size:15px;line-height:1.3'><code>{html.escape(recording.label or '?')}</code> "
            f"{recording.duration:.2f} s<br><span style='font-size:13px;color:#555'>"
            f"{html.escape(name)}</span></div>", layout={"width": "250px"})
        replay = widgets.Button(description="Replay", icon="play", layout={"width": "90px"},
                                tooltip="show it in the live plot and recognise it again")
        label = widgets.Combobox(value=recording.label or "", options=sorted(self.state.vocabulary),
                                 ensure_option=False, placeholder="new label", layout={"width": "170px"})
        relabel = widgets.Button(description="Relabel", icon="tag", layout={"width": "95px"},
                                 tooltip="give it the label typed beside")
        delete = widgets.Button(description="Delete", icon="trash", layout={"width": "90px"},
                                tooltip="delete this recording (asks first)")
        replay.on_click(lambda _: self.panel.run(self.replay, recording))
        relabel.on_click(lambda _: self.panel.run(self.relabel, recording, label.value))
        delete.on_click(lambda _: self.ask_delete(recording))
        box = widgets.HBox([picture, info, replay, label, relabel, delete],
                           layout={"align_items": "center", "gap": "6px"})
        return {"box": box, "recording": recording, "replay": replay, "label": label,
                "relabel": relabel, "delete": delete}
