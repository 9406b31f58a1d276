"""Perform live: the session's clip loops and every gesture performed while it
plays exaggerates it from the moment of the press (``workbench.ui.live``)."""

from __future__ import annotations

from pathlib import Path

import ipywidgets as widgets

from workbench.ui.panels.base import Panel
from workbench.ui.panels.exaggerate import session_clip
from workbench.storage import default_recordings_dir


class LivePanel(Panel):
    key = "live"
    title = "9. Live performance"
    explanation = ("The clip loops; perform a gesture whenever you like. When you release B it is "
                   "recognised and measured, and its limb group is exaggerated from the moment you "
                   "pressed.<br>Orders add up on the timeline (each can be removed); export the whole "
                   "performance when you like it.")

    def build(self):
        self.live = None
        self._clip = None
        self.holder = widgets.VBox([])
        recordings = Path(self.state.recordings_dir) if self.state.recordings_dir else default_recordings_dir()
        self.folder = widgets.Text(value=str(recordings.resolve().parent / "exports"), description="folder",
                                   layout={"width": "420px"})
        self.export_buttons = {}
        for kind, label in (("bvh", "BVH"), ("glb", "glTF (.glb)"), ("html", "HTML page")):
            button = widgets.Button(description=f"Export {label}")
            button.on_click(lambda _, kind=kind: self.run(self.export, kind))
            self.export_buttons[kind] = button
        self.export_list = widgets.HTML("")
        self.state.observe(lambda _: self.when_shown(self.update), ["clip", "recognizer", "limb_groups"])
        return [self.holder, widgets.HBox([self.folder, *self.export_buttons.values()]), self.export_list]

    def locked_reason(self):
        if self.state.recognizer is None:
            return "train the recogniser first"
        if self.state.clip is None:
            return "load a clip in the Exaggerate step first"
        return None

    def set_shown(self, shown: bool) -> None:
        super().set_shown(shown)
        if shown and self.locked_reason() is None:
            if self.live is None or self._clip is not self.state.clip:
                self.run(self.update)
            self.live.play()  # the chosen clip loops while the step is on screen
        elif not shown and self.live is not None:
            self.live.playhead.pause()

    def update(self):
        """A new clip: a new performance (its orders start over); a new
        recogniser or limb groups: the same performance, answered by them."""
        from workbench.ui.live import LivePerformance

        state = self.state
        if state.clip is None or state.clip_positions is None or state.recognizer is None:
            return None
        if self.live is None or self._clip is not state.clip:
            self.live = LivePerformance(session_clip(state), state.recognizer, limb_groups=state.limb_groups,
                                        method=state.method, ground=state.ground,
                                        realtime=self.options.get("realtime", True))
            self._clip = state.clip
            self.holder.children = (self.live.widget,)
        else:
            self.live.set_recognizer(state.recognizer, state.limb_groups)
        return self.live

    def export(self, kind: str, folder=None):
        if self.live is None:
            raise ValueError("nothing to export yet: open this step and perform a gesture")
        path = self.live.export(kind, folder or self.folder.value, expansion=self.state.expansion)
        self.state.exports = [*self.state.exports, str(path)]
        self.export_list.value = "<br>".join(f"<code>{p}</code>" for p in self.state.exports)
        self.say(f"Wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")
        return path
