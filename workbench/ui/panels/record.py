"""Record: one gesture from a Wii Remote, a phone, a file, the simulated remote or a drawing pad.

Hold to record: with a Wii Remote the gesture is what happens while B is held
on the remote (the simulated remote and a replayed file hold it in their
stream); the record button starts listening, and the recording ends by itself at
the release (a thread waits for it, so the kernel stays free), or early when the
button is clicked again. On the drawing pad, pen down to pen up is the gesture.
With the phone source (``workbench.ui.phone``) the phone page's server runs
while that source is chosen and the step is on screen, its address shown as a
QR code; the button on the phone page plays the part of B.

Every recording is written to ``state.recordings_dir`` the moment it ends
(``workbench.capture.io.save_recording``) and that folder is read back when the
panel starts, so a kernel restart loses nothing. Without a folder given, that is
``workbench.storage.default_recordings_dir()``: ``$WORKBENCH_RECORDINGS`` when
set, else the user's data folder (platformdirs), never the current directory, so
a workbench opened from a checkout's notebooks/ writes nothing into the git
tree. File names come from ``storage.new_recording_path`` (the label checked,
the file inside the folder, never replacing another); a file in the folder
that cannot be read is renamed ``*.damaged`` and named in the status line. The
live plot shows ax, ay, az
while samples arrive (updated in place, at most every ``LIVE_EVERY`` samples).
"""

from __future__ import annotations

import html
import threading
import time
from dataclasses import replace
from pathlib import Path

import ipywidgets as widgets
import numpy as np

from workbench import storage
from workbench.capture import io as capture_io
from workbench.capture import simulated
from workbench.capture import sources
from workbench.capture import wiimote
from workbench.motion.bodymap import DEFAULT_GROUP, GROUP_NAMES
from workbench.resources import sample_data
from workbench.storage import RECORDINGS_ENV, default_recordings_dir  # noqa: F401 - re-exported
from workbench.ui import plots
from workbench.ui.drawingpad import PAD_SIZE
from workbench.ui.panels.base import Panel
from workbench.ui.panels.recordings import RecordingsList
from workbench.ui.phone import PhoneControls

SOURCES = {"wiimote": "Wii Remote", "phone": "Phone (its browser)", "replay": "Replay a file",
           "simulated": "Simulated remote", "drawing": "Drawing pad (mouse or pen)"}
LIVE_EVERY = 5


def _find_remotes() -> list:
    """Wii Remotes the driver can see (empty without hidapi or a remote)."""
    try:
        return list(wiimote.find_remotes())
    except (OSError, ImportError):
        return []

# What the record button and the status line say, by source: B is a Wii Remote button.
RECORD_WORDS = {
    "wiimote": ("Record (hold B)", "Pressed: listening; the gesture is what happens while B is held. "
                "Click again to stop early.", "Recording: hold B while you move, release it to end."),
    "simulated": ("Record a simulated gesture", "The simulated remote performs the chosen gesture once.",
                  "Recording: the simulated remote is performing the gesture..."),
    "replay": ("Replay the file", "Plays the recording file as if it were performed now.",
               "Replaying the file..."),
    "phone": ("Record (phone)", "Pressed: listening; the gesture is what happens while the "
              "button on the phone page is held. Click again to stop early.",
              "Recording: hold the button on the phone page while you move, let go to end."),
    "drawing": ("Record (draw on the pad)", "Draw on the pad: pen down starts, pen up ends.",
                "Recording: draw the gesture on the pad."),
}


class RecordPanel(Panel):
    key = "record"
    title = "1. Record a gesture"
    explanation = ("Hold the record button (B on a Wii Remote) while you make the gesture: the "
                   "accelerometer stream between press and release is one recording.<br>"
                   "It is saved to disk at once and joins the vocabulary under its label; each "
                   "gesture selects the limb group it will exaggerate.")

    def build(self):
        state = self.state
        if not state.recordings_dir:
            given = self.options.get("recordings_dir")
            state.recordings_dir = str(Path(given).resolve() if given else default_recordings_dir())
        self.remotes = _find_remotes()
        options = [(SOURCES["replay"], "replay")]
        if self.remotes:
            options.insert(0, (SOURCES["wiimote"], "wiimote"))
        options += [(SOURCES["phone"], "phone"), (SOURCES["simulated"], "simulated"),
                    (SOURCES["drawing"], "drawing")]
        self.source = widgets.Dropdown(options=options, value="wiimote" if self.remotes else "simulated",
                                       description="source")
        gestures = tuple(simulated.GESTURES)
        self.gesture = widgets.Dropdown(options=gestures, description="gesture")
        self.seed = widgets.IntText(value=0, description="seed", layout={"width": "160px"})
        self.path = widgets.Text(placeholder="path/to/recording.csv", description="file")
        self.label = widgets.Combobox(value=gestures[0] if gestures else "", options=list(gestures),
                                      description="label", ensure_option=False)
        self.record_button = widgets.ToggleButton(
            value=False, description="Record (hold B)", icon="circle", button_style="danger",
            layout=widgets.Layout(width="auto", min_width="210px"),  # the longest wording whole
            tooltip="Pressed: listening; the gesture is what happens while B is held. Click again to stop early.")
        self.record_button.observe(self._on_toggle, "value")
        # The label follows the simulated gesture until the user types another one.
        self.gesture.observe(lambda change: self._follow_gesture(change["old"], change["new"]), "value")
        self.live, self.live_lines = plots.line_plot("Acceleration while recording", "time (s)",
                                                     "acceleration (g)", ["x", "y", "z"], height=300)
        self.pad = self._make_pad()
        self.phone = PhoneControls(self.options.get("phone_host"), self.options.get("phone_port", 0))
        self.bundled_button = widgets.Button(description="Add the bundled vocabulary", icon="folder-open",
                                             layout=widgets.Layout(width="auto"))
        self.bundled_button.on_click(lambda _: self.run(self.load_bundled))
        self.vocabulary_box = widgets.VBox([])
        self.source.observe(lambda _: self._show_source_options(announce=True), "value")
        self.source_options = widgets.HBox([])
        self._capture = None
        self._capture_lock = threading.Lock()
        self.capture_thread = None
        self._live_t, self._live_a = [], []
        state.observe(lambda _: self._refresh_vocabulary(), ["vocabulary", "limb_groups"])
        self._reload_saved()
        self._show_source_options()
        self._refresh_vocabulary()
        self.recordings_list = RecordingsList(self)  # view, replay, relabel, delete
        return [widgets.HBox([self.source, self.label]), self.source_options,
                widgets.HBox([self.record_button, self.bundled_button]),
                widgets.HBox([plots.boxed(self.live), self.pad]), self.recordings_list.widget,
                widgets.HTML("<b style='font-size:15px'>Vocabulary (gesture, recordings, limb group)</b>"),
                self.vocabulary_box]

    # -- sources ------------------------------------------------------------------
    def _make_pad(self):
        from workbench.ui.drawingpad import DrawingPad

        self.clock = time.monotonic  # seconds; the stroke's timing
        self.drawing_pad = DrawingPad(lambda xy, t: self.run(self.keep_stroke, xy, t),
                                      size=PAD_SIZE, clock=lambda: self.clock())
        self.canvas = self.drawing_pad.canvas
        return self.canvas

    def _follow_gesture(self, old, new):
        if self.label.value in ("", old):
            self.label.value = new

    def _show_source_options(self, announce: bool = False):
        kind = self.source.value
        description, tooltip, _ = RECORD_WORDS.get(kind, RECORD_WORDS["wiimote"])
        with self.record_button.hold_sync():
            self.record_button.description = description
            self.record_button.tooltip = tooltip
        if announce and kind != "drawing" and self.label.value:
            # Never carry the label over silently: a new source is often a new gesture.
            self.say(f"The next recording will be labelled \u201c{self.label.value}\u201d: change the label "
                     "first if you will perform another gesture.", "#1864ab")
        self._use_phone(kind == "phone" and self.shown)
        children = {"simulated": [self.gesture, self.seed], "replay": [self.path],
                    "phone": [self.phone.box]}.get(kind, [])
        self.source_options.children = children
        self.pad.layout.display = None if kind == "drawing" else "none"
        self.record_button.disabled = kind == "drawing"
        if kind == "drawing":
            self.say("Draw the gesture on the pad: pen down starts the recording, pen up ends it.",
                     "#1864ab")

    def _use_phone(self, use: bool):
        """The phone page's server runs only while the phone source is chosen and shown
        (stopped during a recording, the samples so far are kept as a partial one)."""
        if not use:
            self.phone.hide()
            return
        try:
            self.phone.show()
        except OSError as error:
            self.say(f"The phone source cannot start: {error}", "#c92a2a")

    def set_shown(self, shown: bool) -> None:
        super().set_shown(shown)
        if getattr(self, "phone", None) is not None:
            self._use_phone(shown and self.source.value == "phone")

    def _on_sample(self, t: float, accel):
        self._live_t.append(float(t))
        self._live_a.append(np.asarray(accel, dtype=np.float64).reshape(3))
        if len(self._live_t) % LIVE_EVERY == 0:
            plots.set_lines(self.live_lines, self._live_t, np.array(self._live_a).T)

    def _sample_callback(self):
        """A source's on_sample gets a ``wiimote.Sample`` (t, accel, buttons, raw)."""
        return lambda sample: self._on_sample(sample.t, sample.accel)

    def _make_source(self):
        kind = self.source.value
        realtime = bool(self.options.get("realtime", True))
        if kind == "replay":
            path = self.path.value.strip()
            if not path:
                raise ValueError("give the path of a recording file to replay")
            return sources.ReplaySource(path, realtime=realtime)
        if kind == "simulated":
            return sources.SimulatedSource(self.gesture.value, seed=int(self.seed.value), realtime=realtime)
        if kind == "wiimote":
            return sources.WiimoteSource(self.remotes[0].path)
        if kind == "phone":
            return self.phone.source()
        raise ValueError(f"source {kind!r} records from the drawing pad, not the record button")

    def _on_toggle(self, change):
        if not change["new"]:
            if self._capture is not None:  # not when the waiting thread lifts the button
                self.run(self.stop)
            return
        try:
            self.run(self.start)
        except Exception:
            self.record_button.value = False
            raise

    def start(self):
        """Start listening to the selected source (the button going down); a
        thread waits for the release of B and keeps the recording."""
        label = self.label.value.strip()
        if label:  # refused before the capture, not after it (the take would be lost)
            storage.check_label(label)
        self._live_t, self._live_a = [], []
        plots.set_lines(self.live_lines, [], np.zeros((3, 0)))
        source = self._make_source()
        source.start(self._sample_callback())
        with self._capture_lock:
            self._capture = source
        self.capture_thread = threading.Thread(target=self._wait_for_release, args=(source,),
                                               name="workbench-record", daemon=True)
        self.capture_thread.start()
        self.say(RECORD_WORDS.get(self.source.value, RECORD_WORDS["wiimote"])[2], "#c92a2a")

    def _claim(self, source) -> bool:
        """Whether the caller (the waiting thread or ``stop``) is the one that keeps
        ``source``'s recording: the first to claim it; the other leaves it alone."""
        with self._capture_lock:
            if source is None or self._capture is not source:
                return False
            self._capture = None
            return True

    def _wait_for_release(self, source):
        try:
            try:
                recording, error = source.wait(), None
            except Exception as raised:  # noqa: BLE001 - shown in the status line below
                recording, error = None, raised
            if not self._claim(source):
                return  # stop() was clicked meanwhile: it keeps the recording
            try:
                self.run(self._conclude, recording, error)
            except Exception:  # shown in the status line and kept in last_error by run()
                pass
        finally:
            self.record_button.value = False  # the button comes back up

    def stop(self):
        """The button clicked again before the release: keep what was recorded
        (unless the waiting thread already kept it: a recording is saved once)."""
        source = self._capture
        if not self._claim(source):
            return None
        try:
            recording, error = source.stop(), None
        except Exception as raised:  # noqa: BLE001 - handled by _conclude
            recording, error = None, raised
        return self._conclude(recording, error)

    def _conclude(self, recording, error):
        """Keep ``recording``; after a capture error keep what the error carries
        (a disconnect's ``error.recording``, the samples so far) as a partial
        recording, then say what happened; any other error is raised."""
        if error is None:
            return self.keep(recording)
        partial = getattr(error, "recording", None)
        if partial is None or not partial.n_samples:
            raise error
        partial = replace(partial, metadata=dict(partial.metadata, partial=True,
                                                 error=f"{type(error).__name__}: {error}"))
        kept = self.keep(partial)
        self.say(f"{type(error).__name__}: {error}. Saved the {kept.n_samples} samples "
                 f"({kept.duration:.2f} s) recorded before it as {self.last_path.name} "
                 "(partial in its metadata).", "#e67700")
        return kept

    def keep(self, recording):
        """Label the recording, save it at once and add it to the session."""
        label = self.label.value.strip() or recording.label
        if not label:
            raise ValueError("give the gesture a label before recording")
        recording = recording.with_label(storage.check_label(label))
        folder = Path(self.state.recordings_dir)
        folder.mkdir(parents=True, exist_ok=True)
        path = storage.new_recording_path(folder, label, len(self.state.recordings))
        capture_io.save_recording(recording, path, overwrite=False)
        self.state.add_recording(recording, path)
        plots.set_lines(self.live_lines, recording.t, recording.accel.T)
        self.say(f"Saved {recording.n_samples} samples ({recording.duration:.2f} s) as {path.name}")
        self.last_path = path
        return recording

    # -- drawing pad --------------------------------------------------------------
    def keep_stroke(self, xy, t):
        """Turn a drawn stroke (xy (n, 2) pixels, t (n,) seconds) into a saved recording."""
        label = self.label.value.strip()
        if not label:
            raise ValueError("give the gesture a label before drawing it")
        recording = sources.drawing_to_recording(np.asarray(xy), np.asarray(t), label=label)
        return self.keep(recording)

    # -- vocabulary ---------------------------------------------------------------
    def _reload_saved(self):
        folder = Path(self.state.recordings_dir)
        if not folder.is_dir() or not any(folder.glob("*.csv")):
            return
        vocabulary = capture_io.load_vocabulary(folder, errors="report")
        for label in sorted(vocabulary):
            for recording, path in zip(vocabulary[label], vocabulary.files[label]):
                self.state.add_recording(recording, path)
        # A file that cannot be read is kept, renamed aside, so the next start is clean.
        problems = []
        for problem in vocabulary.problems:
            moved = storage.set_aside(problem.path)
            kept = f" (kept as {moved.name})" if moved is not None else ""
            problems.append(f"{problem.path.name}{kept}: {problem.message}")
        self.damaged_files = problems
        self.say(f"Reloaded {sum(map(len, vocabulary.values()))} recordings from {folder}"
                 + (f"; could not read {'; '.join(problems)}" if problems else ""),
                 "#e67700" if problems else "#2b8a3e")

    def load_bundled(self):
        """Add sample_data/gestures (train split) and its test split for the confusion matrix."""
        folder = Path(self.options.get("sample_data") or sample_data()) / "gestures"
        if not (folder / capture_io.MANIFEST_NAME).exists():
            raise FileNotFoundError(f"{folder / capture_io.MANIFEST_NAME}: the bundled vocabulary is not there")
        train = capture_io.load_vocabulary(folder, split="train")
        test = capture_io.load_vocabulary(folder, split="test")
        state = self.state
        with state.hold_trait_notifications():
            vocabulary = storage.merge_vocabularies(state.vocabulary, train)
            state.vocabulary = vocabulary
            state.test_vocabulary = storage.merge_vocabularies(state.test_vocabulary, test)
            groups = {label: group for label, group in train.groups.items() if group in GROUP_NAMES}
            state.limb_groups = {**{label: DEFAULT_GROUP for label in vocabulary}, **state.limb_groups, **groups}
        self.say(f"Added {sum(map(len, train.values()))} training and {sum(map(len, test.values()))} "
                 f"test recordings of {len(train)} gestures from {folder}")

    def _refresh_vocabulary(self):
        rows = []
        for label in sorted(self.state.vocabulary):
            group = widgets.Dropdown(options=GROUP_NAMES, value=self.state.limb_groups.get(label, DEFAULT_GROUP),
                                     layout={"width": "160px"})
            group.observe(lambda change, label=label: self._set_group(label, change["new"]), "value")
            rows.append(widgets.HBox([
                widgets.HTML(f"<code style='font-size:15px'>{html.escape(label)}</code>",
                             layout={"width": "200px"}),
                widgets.HTML(f"{len(self.state.vocabulary[label])}", layout={"width": "50px"}), group]))
        self.group_selectors = {label: row.children[2] for label, row in
                                zip(sorted(self.state.vocabulary), rows)}
        self.vocabulary_box.children = rows or [widgets.HTML("<i>No gesture yet.</i>")]
        self.label.options = sorted(set(self.label.options) | set(self.state.vocabulary))

    def _set_group(self, label, group):
        self.state.limb_groups = {**self.state.limb_groups, label: group}
