"""Train: one Gaussian-mixture HMM per gesture, trained in a thread.

The trained recognizer is saved beside the recordings (``recognizer.npz`` in
``state.recordings_dir``, no pickle) and read back when a new session opens that
folder, so a kernel restart does not lose it either.

Training runs in a background thread so the kernel keeps answering widget
messages; the recognizer's ``on_iteration(label, iteration, loglik)`` moves the
progress bar and grows each gesture's log-likelihood curve in place.
"""

from __future__ import annotations

import threading
from pathlib import Path

import ipywidgets as widgets
import numpy as np

from workbench.recognition import recognizer as recognizer_stage
from workbench.storage import excerpt, set_aside
from workbench.ui import palette, plots
from workbench.ui.palette import gesture_colors
from workbench.ui.panels.base import Panel

SAVED_NAME = "recognizer.npz"

# session trait -> GestureRecognizer setting
SETTINGS = {"n_states": "n_states", "n_mixtures": "n_mix", "n_iterations": "n_iter",
            "n_frames": "n_frames", "n_components": "n_components", "n_copies": "n_copies",
            "snr": "snr", "noise_kind": "noise"}


def recognizer_options(state) -> dict:
    """``GestureRecognizer.from_recipe`` arguments: the session's recipe name
    (``"recipe"``) and the parameters its sliders override."""
    options = {setting: getattr(state, name) for name, setting in SETTINGS.items()}
    if options["n_components"] == 0:  # 0 on the slider: every component (the config's None)
        options["n_components"] = None
    recipe = recognizer_stage.RECIPES[state.recognizer_config]
    # A recipe that keeps each gesture's duration (n_frames None) or ties the
    # states to it has no use for the frames or states slider.
    if recipe["n_frames"] is None:
        options.pop("n_frames")
    if recipe["states_per_frame"] is not None:
        options.pop("n_states")
    return {"recipe": state.recognizer_config, "random_state": 0, **options}


def adopt_config(state, name: str):
    """Set the session's sliders to a recognizer config's values (``n_components``
    None, every PCA component, is 0 on the slider), so that training with the
    sliders untouched trains exactly the named config."""
    config = recognizer_stage.CONFIGS[name]
    with state.hold_trait_notifications():
        state.recognizer_config = name
        for trait, setting in SETTINGS.items():
            value = config.get(setting)
            if trait == "n_components" and value is None:
                value = 0  # keep every component, as the config says
            if value is not None:
                setattr(state, trait, value)


def confusion(recognizer, vocabulary) -> dict:
    """Performed x recognized counts over ``vocabulary`` (label -> recordings), through
    ``workbench.recognition.evaluate.classification_report``."""
    from workbench.recognition.evaluate import classification_report

    labels = sorted(set(recognizer.models) | set(vocabulary))
    true, predicted, rejected = [], [], []
    for label, recordings in vocabulary.items():
        for recording in recordings:
            prediction = recognizer.predict(recording)
            true.append(label)
            predicted.append(prediction.best_label)
            rejected.append(not prediction.accepted)
    report = classification_report(true, predicted, labels, rejected=rejected)
    return {"labels": labels, "matrix": np.asarray(report["confusion"], dtype=np.int64),
            "rejected": int(sum(rejected)), "accuracy": report["accuracy"]}


class TrainPanel(Panel):
    key = "train"
    title = "4. Train the hidden Markov models"
    explanation = ("Each gesture gets an HMM: a few hidden states (phases of the movement) that emit "
                   "the PCA features through a mixture of Gaussians.<br>Baum-Welch raises the "
                   "likelihood of the training copies at every iteration; the curves show it converging.")

    def build(self):
        configs = recognizer_stage.CONFIGS
        self.config = widgets.Dropdown(options=list(configs), value=self.state.recognizer_config
                                       if self.state.recognizer_config in configs else list(configs)[0],
                                       description="settings")
        self.config.observe(lambda change: adopt_config(self.state, change["new"]), "value")
        adopt_config(self.state, self.config.value)
        self.n_states = self.bound("n_states", widgets.IntSlider(min=1, max=64, description="states"))
        self.n_mixtures = self.bound("n_mixtures", widgets.IntSlider(min=1, max=5, description="mixtures"))
        self.n_iterations = self.bound("n_iterations", widgets.IntSlider(min=1, max=50,
                                                                         description="iterations"))
        self.train_button = widgets.Button(description="Train", icon="cogs", button_style="primary")
        self.train_button.on_click(lambda _: self.train())
        self.progress = widgets.IntProgress(value=0, min=0, max=1, description="progress")
        self.curve_figure, self.curves = plots.line_plot("How well each model fits", "training round",
                                                         "log-likelihood", ["-"], width=540, height=340)
        self.matrix_figure, self.matrix = plots.matrix_plot("Test performances")
        self.matrix_note = widgets.HTML("<div style='font-size:16px;color:#555;width:480px'>The table of "
                                        "answers (the confusion matrix) appears here after training: one "
                                        "row per gesture performed, one column per answer.</div>")
        self.thread = None
        self.state.observe(lambda _: self.refresh_lock(), "vocabulary")
        self._reload()
        return [widgets.HBox([self.config, self.n_states, self.n_mixtures, self.n_iterations]),
                widgets.HBox([self.train_button, self.progress]),
                widgets.HBox([plots.boxed(self.curve_figure), widgets.VBox([self.matrix_note, self.matrix_figure])],
                             layout={"flex_flow": "row wrap"})]

    def saved_path(self) -> Path | None:
        return Path(self.state.recordings_dir) / SAVED_NAME if self.state.recordings_dir else None

    def _reload(self):
        path = self.saved_path()
        if path is None or not path.exists() or self.state.recognizer is not None:
            return
        try:
            recognizer = recognizer_stage.GestureRecognizer.load(path)
        except Exception as error:  # noqa: BLE001 - a damaged file must not stop the app
            # Whatever is wrong with the saved file, the workbench starts: the file
            # is kept aside (renamed) and the status line says which one it was.
            moved = set_aside(path)
            kept = f"; kept as {moved.name}" if moved is not None else ""
            self.say(f"Could not read the saved recognizer {path} ({type(error).__name__}: "
                     f"{excerpt(str(error), 200)}){kept}. Train again.", "#e67700")
            return
        self.state.recognizer = recognizer
        self.say(f"Reloaded the recognizer saved in {path} ({len(recognizer.models)} gestures); "
                 "train again after new recordings.")

    def locked_reason(self):
        if len(self.state.vocabulary) < 2:
            return "the vocabulary needs at least two gestures to tell apart"
        return None

    def train(self, wait: bool = False):
        """Start training in a thread (``wait=True`` joins it and raises its error)."""
        if self.thread is not None and self.thread.is_alive():
            self.say("Already training...", "#e67700")
            return self.thread
        self.train_button.disabled = True
        self.thread = threading.Thread(target=self._worker, name="workbench-train", daemon=True)
        self.thread.start()
        if wait:
            self.thread.join()
            if self.last_error is not None:
                raise self.last_error
        return self.thread

    def _worker(self):
        try:
            self.run(self.fit)
        except Exception:  # shown in the status line and kept in last_error by run()
            pass
        finally:
            self.train_button.disabled = False

    def fit(self):
        state = self.state
        vocabulary = dict(state.vocabulary)
        labels = sorted(vocabulary)
        total = len(labels) * state.n_iterations
        self.progress.max, self.progress.value = total, 0
        history = {label: [] for label in labels}
        self.say(f"Training {len(labels)} models...", "#1864ab")

        def on_iteration(label, iteration, loglik):
            history.setdefault(label, []).append(float(loglik))
            self.progress.value = min(total, sum(map(len, history.values())))
            self._draw_curves(history)

        options = recognizer_options(state)
        recognizer = recognizer_stage.GestureRecognizer.from_recipe(options.pop("recipe"), **options)
        recognizer.fit(vocabulary, on_iteration=on_iteration)
        curves = {label: list(map(float, values)) for label, values in
                  (getattr(recognizer, "training_history", None) or history).items()}
        self._draw_curves(curves)
        self.progress.value = total
        test = dict(state.test_vocabulary) or vocabulary
        result = confusion(recognizer, {label: recs for label, recs in test.items() if label in labels})
        if len(result["labels"]) >= 2:
            plots.set_matrix(self.matrix, result["labels"], result["matrix"], figure=self.matrix_figure)
            self.matrix_note.value = ("<div style='font-size:16px;color:#555;width:480px'>Each row: the "
                                      "gesture performed; each column: what it was recognized as. The "
                                      "diagonal counts the right answers.</div>")
        with state.hold_trait_notifications():
            state.training_curves = curves
            state.confusion = result
            state.recognizer = recognizer
        where = "test repetitions" if state.test_vocabulary else "training recordings (no test split)"
        saved = self.saved_path()
        if saved is not None:
            saved.parent.mkdir(parents=True, exist_ok=True)
            saved = recognizer.save(saved)
        self.say(f"Trained. Accuracy on the {where}: {100 * result['accuracy']:.1f}% "
                 f"({result['rejected']} rejected as unknown)" + (f"; saved as {saved}" if saved else ""))
        return recognizer

    def _draw_curves(self, history):
        labels = sorted(label for label in history if len(history[label]))
        # at least two points: bqplot squeezes a (1, 1) array to a scalar it rejects
        longest = max([len(history[label]) for label in labels] + [2])
        # Models stop at different iterations; bqplot draws no NaN (the front
        # end logs errors for it), so a shorter curve repeats its last point:
        # zero-length segments that draw nothing past where EM stopped.
        xs = np.tile(np.arange(1, longest + 1, dtype=np.float64), (len(labels), 1))
        ys = np.zeros((len(labels), longest))
        for row, label in enumerate(labels):
            curve = np.asarray(history[label], dtype=np.float64)
            ys[row, :len(curve)], ys[row, len(curve):] = curve, curve[-1]
            xs[row, len(curve):] = len(curve)
        if len(labels) <= 1 or (xs == xs[0]).all():
            xs = xs[0] if len(labels) else xs[0:0].ravel()  # one shared x
        colors = gesture_colors(self.state.vocabulary)
        plots.set_lines(self.curves, xs, ys, labels=labels,
                        colors=[colors.get(label, palette.NEUTRAL) for label in labels])
