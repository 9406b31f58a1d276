"""Augment: noisy copies of one recording, drawn under the original."""

from __future__ import annotations

import ipywidgets as widgets
import numpy as np

from workbench.recognition import augment as augment_stage
from workbench.ui import palette, plots
from workbench.ui.panels.base import Panel

AXES = ("ax", "ay", "az")

COPY = "#b0b0b0"  # the noisy copies, behind the recording


def gesture_samples(recording) -> np.ndarray:
    """The order (press window) of a recording as an (n, 3) array in g."""
    return np.asarray(recording.trimmed().accel)


class AugmentPanel(Panel):
    key = "augment"
    title = "2. Augment with noise"
    explanation = ("One performance is too few to train on, so noisy copies stand in for more. "
                   "The SNR is signal variance / noise variance per axis:<br>4 means the noise is "
                   "half as large as the signal's spread (the paper finds about 4 works best).")

    def build(self):
        state = self.state
        self.kind = self.bound("noise_kind", widgets.Dropdown(options=augment_stage.NOISE_KINDS, description="noise"))
        self.snr = self.bound("snr", widgets.FloatLogSlider(base=10, min=-0.5, max=1.5, step=0.05,
                                                            description="SNR", readout_format=".2f"))
        self.copies = self.bound("n_copies", widgets.IntSlider(min=0, max=50, description="copies"))
        self.sample = widgets.Dropdown(description="gesture")
        self.axis = widgets.ToggleButtons(options=[(a, i) for i, a in enumerate(AXES)],
                                          value=0, style={"button_width": "50px"})
        self.figure, self.lines = plots.line_plot("The recording and its noisy copies", "sample",
                                                  "acceleration (g)", ["copies", "original"], width=560,
                                                  height=320)
        for widget in (self.kind, self.snr, self.copies, self.sample, self.axis):
            widget.observe(lambda _: self.run(self.update), "value")
        state.observe(lambda _: self._refresh_samples(), "vocabulary")
        self._refresh_samples()
        return [widgets.HBox([self.kind, self.snr, self.copies]), widgets.HBox([self.sample, self.axis]),
                plots.boxed(self.figure)]

    def locked_reason(self):
        return None if self.state.vocabulary else "record a gesture (or add the bundled vocabulary) first"

    def _refresh_samples(self):
        options = [(f"{label} #{i + 1}", (label, i)) for label in sorted(self.state.vocabulary)
                   for i in range(len(self.state.vocabulary[label]))]
        current = self.sample.value
        self.sample.options = options
        values = [value for _, value in options]
        if values:  # keep the choice when it still exists, else the first gesture
            self.sample.value = current if current in values else values[0]
        self.refresh_lock()

    def copies_of(self, recording):
        """(C, n, 3) noisy copies of a recording's order with the session's settings."""
        n = max(1, self.state.n_copies)
        return augment_stage.augment(gesture_samples(recording), n, self.state.snr, kind=self.state.noise_kind,
                               seed=0)

    def update(self):
        if self.sample.value is None:
            return None
        label, index = self.sample.value
        recording = self.state.vocabulary[label][index]
        original = gesture_samples(recording)
        copies = self.copies_of(recording) if self.state.n_copies else np.zeros((0,) + original.shape)
        axis = self.axis.value
        ys = np.vstack([copies[:, :, axis], original[None, :, axis]])
        colors = [COPY] * copies.shape[0] + [palette.FIGURE]
        plots.set_lines(self.lines, np.arange(original.shape[0]), ys,
                        labels=[f"copy {i + 1}" for i in range(copies.shape[0])] + ["original"], colors=colors)
        self.figure.legend.value = plots.legend_html(["noisy copies", "the recording"], [COPY, palette.FIGURE])
        with self.lines.hold_sync():
            self.lines.opacities = [0.6] * copies.shape[0] + [1.0]
        return copies
