"""Recognize: a performed or replayed gesture -> every model's log-likelihood,
the winner (or "unknown"), and its magnitude and duration as the exaggeration order."""

from __future__ import annotations

import html
from pathlib import Path

import ipywidgets as widgets
import numpy as np

from workbench.ui import plots
from workbench.ui.palette import gesture_colors
from workbench.capture import measure
from workbench.capture import simulated
from workbench.ui.panels.base import Panel

WINNER, OTHER = "#2b8a3e", "#74c0fc"


def confidences(prediction) -> tuple[dict, float | None]:
    """How sure the recogniser is: label -> probability, and the rejection line.

    From the per-frame log-likelihoods l_i = log P(O | lambda_i) / T (T frames:
    the Forward score grows with the length, the per-frame one does not),
    ``p_i = exp(l_i) / Z`` over every gesture and one more "unknown" choice whose
    score is the best gesture's rejection threshold. The best gesture is accepted
    exactly when its probability is above the unknown's, which is returned as
    the line to draw (None when the recogniser has no threshold).
    """
    log_likelihoods = {label: float(value) for label, value in prediction.log_likelihoods.items()}
    best = log_likelihoods.get(prediction.best_label, float("nan"))
    per_frame = float(prediction.per_frame)
    frames = best / per_frame if np.isfinite(best) and np.isfinite(per_frame) and per_frame != 0 else 1.0
    scores = {label: value / frames for label, value in log_likelihoods.items() if np.isfinite(value)}
    threshold = float(prediction.threshold)
    extra = [threshold] if np.isfinite(threshold) else []
    values = np.array(list(scores.values()) + extra, dtype=np.float64)
    if not len(values):
        return {label: 0.0 for label in log_likelihoods}, None
    weights = np.exp(values - values.max())
    weights /= weights.sum()
    probabilities = dict(zip(scores, (float(w) for w in weights[:len(scores)])))
    probabilities.update({label: 0.0 for label in log_likelihoods if label not in scores})
    return probabilities, (float(weights[-1]) if extra else None)


class RecognizePanel(Panel):
    key = "recognize"
    title = "5. Recognize a gesture"
    explanation = ("Perform a gesture: every gesture's model says how likely it is (the bars, best on "
                   "top); the best wins if its bar passes the dashed line, else the answer is unknown.<br>"
                   "How far and how long the hand moved become the order: how much (the magnitude B) and "
                   "for how long to exaggerate.")

    def build(self):
        options = [("the simulated remote", "simulated"), ("a test repetition", "test"),
                   ("the last recording", "last")]
        self.source = widgets.Dropdown(options=options, description="perform with")
        self.gesture = widgets.Dropdown(options=list(simulated.GESTURES), description="gesture")
        self.seed = widgets.IntText(value=100, description="seed", layout={"width": "160px"})
        self.size = widgets.FloatSlider(value=1.0, min=0.3, max=2.0, step=0.05, description="size")
        self.test_choice = widgets.Dropdown(description="repetition")
        self.go = widgets.Button(description="Recognize", icon="search", button_style="primary")
        self.go.on_click(lambda _: self.run(self.recognize))
        # Live, as in Teachable Machine: each recording is recognized the moment it ends.
        self.live = widgets.ToggleButton(value=False, description="Live: recognize each new recording",
                                         icon="bolt", layout={"width": "300px"},
                                         tooltip="every recording made in the Record step is recognised "
                                                 "as soon as it ends")
        self._seen = len(self.state.recordings)
        self.state.observe(self._on_recordings, "recordings")
        self.figure, self.bars, self.threshold_line = plots.probability_plot(width=560, height=360)
        self.verdict = widgets.HTML("")
        # Learning from use: the user confirms or corrects every recognition.
        self.right = widgets.Button(description="right", icon="check", disabled=True,
                                    tooltip="the recognition was right: learn from this performance")
        self.wrong = widgets.Button(description="wrong, it was", icon="times", disabled=True,
                                    tooltip="learn this performance as the gesture chosen beside")
        self.correct_label = widgets.Dropdown(options=[], layout={"width": "180px"}, disabled=True)
        self.right.on_click(lambda _: self.run(self.confirm, None))
        self.wrong.on_click(lambda _: self.run(self.confirm, self.correct_label.value))
        self.source.observe(lambda _: self._show_options(), "value")
        self.options_box = widgets.HBox([])
        self.state.observe(lambda _: self._refresh(), ["recognizer", "test_vocabulary", "recordings"])
        self._refresh()
        self._show_options()
        return [widgets.HBox([self.source, self.go, self.live]), self.options_box,
                widgets.HBox([self.figure, self.verdict]),
                widgets.HBox([self.right, self.wrong, self.correct_label])]

    def _on_recordings(self, change):
        recordings = change["new"]
        new = len(recordings) > self._seen
        self._seen = len(recordings)
        if new and self.live.value and self.state.recognizer is not None:
            self.run(self.recognize, recordings[-1])

    def locked_reason(self):
        return None if self.state.recognizer is not None else "train the recognizer first"

    def _refresh(self):
        tests = [(f"{label} #{i + 1}", (label, i)) for label in sorted(self.state.test_vocabulary)
                 for i in range(len(self.state.test_vocabulary[label]))]
        self.test_choice.options = tests
        if tests:
            self.test_choice.value = tests[0][1]
        self.refresh_lock()

    def _show_options(self):
        self.options_box.children = {"simulated": [self.gesture, self.seed, self.size],
                                     "test": [self.test_choice]}.get(self.source.value, [])

    def performance(self):
        """The Recording to recognize, from the selected source."""
        kind = self.source.value
        if kind == "simulated":
            return simulated.simulate_gesture(self.gesture.value, seed=int(self.seed.value),
                                                   size=float(self.size.value))
        if kind == "test":
            if self.test_choice.value is None:
                raise ValueError("there are no test repetitions: add the bundled vocabulary")
            label, index = self.test_choice.value
            return self.state.test_vocabulary[label][index]
        if not self.state.recordings:
            raise ValueError("nothing recorded yet")
        return self.state.recordings[-1]

    def recognize(self, recording=None):
        recording = self.performance() if recording is None else recording
        state = self.state
        prediction = state.recognizer.predict(recording)
        measurement = measure.measure(recording)
        probabilities, limit = confidences(prediction)
        winner = prediction.label if prediction.accepted else None
        plots.set_probabilities(self.bars, self.threshold_line, probabilities,
                                gesture_colors(state.vocabulary or probabilities), winner=winner, limit=limit)
        with state.hold_trait_notifications():
            state.performed = recording
            state.prediction = prediction
            state.measurement = measurement
            if winner is not None:
                state.order_group = state.limb_groups.get(winner, state.order_group)
            state.order_magnitude = float(measurement.magnitude)
            state.order_duration = float(max(measurement.duration_s, 0.05))
            state.order_ready = True
        self._pending = (recording, prediction)
        self.correct_label.options = [label for label in prediction.ranking
                                      if label != prediction.label]
        self.right.disabled = not prediction.accepted
        self.wrong.disabled = self.correct_label.disabled = not self.correct_label.options
        name = (f"<b style='color:{WINNER}'>{html.escape(winner)}</b>" if winner else
                f"<b style='color:#c92a2a'>unknown</b> (closest: {html.escape(prediction.best_label)})")
        self.verdict.value = (
            f"<div style='font-size:17px;line-height:1.6'>Recognized: {name}<br>"
            f"magnitude B = {measurement.magnitude:.2f}<br>"
            f"hand moved {measurement.displacement_m:.2f} m<br>"
            f"duration {measurement.duration_s:.2f} s<br>"
            f"order: exaggerate <code>{html.escape(state.order_group)}</code></div>")
        return prediction

    def recognize_again(self, recording) -> str | None:
        """A recording replayed from the record step's list, recognised again when
        there is a recognizer; returns what it was recognised as (or None)."""
        if self.state.recognizer is None:
            return None
        prediction = self.run(self.recognize, recording)
        probabilities, _ = confidences(prediction)
        if not prediction.accepted:
            return f"recognized as unknown (closest: {prediction.best_label})"
        return f"recognized as {prediction.label} ({probabilities[prediction.label]:.0%})"

    def confirm(self, label: str | None):
        """The user's answer to the last recognition: ``None`` = right (its label),
        otherwise the gesture it really was. The recogniser adapts to the
        performance at once and is saved beside the recordings."""
        pending = getattr(self, "_pending", None)
        if pending is None:
            raise ValueError("recognize a gesture first")
        recording, prediction = pending
        label = prediction.label if label is None else str(label)
        if label == "unknown":
            raise ValueError("an unknown gesture has no label to learn: choose the gesture it was")
        recognizer = self.state.recognizer
        recognizer.adapt(recording, label)
        self._pending = None
        self.right.disabled = self.wrong.disabled = self.correct_label.disabled = True
        from workbench.ui.panels.train import SAVED_NAME

        saved = None
        if self.state.recordings_dir:
            saved = Path(self.state.recordings_dir) / SAVED_NAME
            saved.parent.mkdir(parents=True, exist_ok=True)
            saved = recognizer.save(saved)
        count = len(recognizer.templates_[label])
        self.say(f"Learned this performance as {label} ({count} performances kept for it)"
                 + (f"; saved as {saved}" if saved else ""))
        return label
