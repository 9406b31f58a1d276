"""Features: spline resampling to a fixed length, then PCA fitted on every frame."""

from __future__ import annotations

import ipywidgets as widgets
import numpy as np

from workbench.ui import plots
from workbench.ui.palette import gesture_colors
from workbench.ui.panels.augment import gesture_samples
from workbench.recognition import features as feature_stage
from workbench.ui.panels.base import Panel


class FeaturesPanel(Panel):
    key = "features"
    title = "3. Resample and project (PCA)"
    explanation = ("Every gesture is resampled to the same number of frames with a cubic spline, so "
                   "slow and fast performances line up.<br>PCA then turns the three axes into a few "
                   "decorrelated features, ordered by how much of the variance each explains.")

    def build(self):
        self.n_frames = self.bound("n_frames", widgets.IntSlider(min=8, max=80, description="frames"))
        self.n_components = self.bound("n_components", widgets.IntSlider(
            min=0, max=3, description="components (0 = all)"))
        self.gesture = widgets.Dropdown(description="gesture")
        self.time_figure, self.time_lines = plots.line_plot("Features over time", "frame", "value",
                                                            ["PC1", "PC2", "PC3"], width=460, height=300)
        self.scatter_figure, self.scatter = plots.scatter_plot("Every frame, by gesture",
                                                               "PC1", "PC2", width=460, height=380)
        self.variance_figure, self.variance = plots.bar_plot("Share of the movement", "fraction",
                                                             width=320, height=300)
        for widget in (self.n_frames, self.n_components, self.gesture):
            widget.observe(lambda _: self.when_shown(self.update), "value")
        self.state.observe(lambda _: self._refresh(), "vocabulary")
        self._refresh()
        return [widgets.HBox([self.n_frames, self.n_components, self.gesture]),
                widgets.HBox([plots.boxed(self.time_figure), self.variance_figure], layout={"flex_flow": "row wrap"}),
                plots.boxed(self.scatter_figure)]

    def locked_reason(self):
        return None if self.state.vocabulary else "record a gesture (or add the bundled vocabulary) first"

    def _refresh(self):
        labels = sorted(self.state.vocabulary)
        current = self.gesture.value
        self.gesture.options = labels
        if current in labels:
            self.gesture.value = current
        if self.refresh_lock() is None and labels:
            self.when_shown(self.update)  # the PCA is fitted (and drawn) once the step is on screen

    def update(self):
        vocabulary = self.state.vocabulary
        labels = sorted(vocabulary)
        if not labels:
            return None
        sequences = [gesture_samples(r) for label in labels for r in vocabulary[label]]
        owners = np.array([i for i, label in enumerate(labels) for _ in vocabulary[label]])
        pipeline = feature_stage.FeaturePipeline(self.state.n_frames,
                                                 self.state.n_components or None).fit(sequences)  # 0: all
        self.state.pipeline = pipeline
        projected = pipeline.transform(sequences)                 # (N, T, k)
        k = projected.shape[2]
        chosen = self.gesture.value if self.gesture.value in labels else labels[0]
        first = int(np.flatnonzero(owners == labels.index(chosen))[0])
        plots.set_lines(self.time_lines, np.arange(projected.shape[1]), projected[first].T,
                        labels=[f"PC{i + 1}" for i in range(k)])
        points = projected.reshape(-1, k)
        colors = gesture_colors(vocabulary)
        self.scatter.scales["color"].colors = [colors[label] for label in labels]
        self.scatter_figure.legend.value = plots.legend_html(labels, [colors[label] for label in labels])
        with self.scatter.hold_sync():
            self.scatter.x = points[:, 0]
            self.scatter.y = points[:, 1] if k > 1 else np.zeros(points.shape[0])
            self.scatter.color = np.repeat(owners, projected.shape[1])
        plots.round_ticks(self.scatter_figure, self.scatter)
        with self.variance.hold_sync():
            self.variance.x = [f"PC{i + 1}" for i in range(k)]
            self.variance.y = np.asarray(pipeline.explained_variance_ratio_, dtype=np.float64)
        plots.round_ticks(self.variance_figure, self.variance)
        self.say(f"{len(sequences)} recordings of {len(labels)} gestures -> {projected.shape[1]} frames x "
                 f"{k} features; {100 * float(np.sum(pipeline.explained_variance_ratio_)):.1f}% of the "
                 f"variance kept")
        return projected
