"""Mesh: the 16-segment character deformed by the result (stretched along the
bones, thickened by MS_i = magnitude + i * F), next to the undeformed one.

The geometry and the two morph targets of every segment go to the browser once
(``MeshView.build``); the motion is keyframe tracks: each segment's position and
quaternion, and the two morph weights. Moving the F slider only changes the
girth weights, so only new weight tracks are sent: the transform tracks are
reused.
"""

from __future__ import annotations

from dataclasses import replace

import ipywidgets as widgets
import numpy as np

from workbench.ui.panels.base import Panel, stage
from workbench.ui.tracks import morph_weight_tracks, transform_tracks
from workbench.ui.view3d import COLOURS, MeshView, make_track


def undeformed(result):
    """The original motion as a result with no exaggeration (fade 0): the mesh
    only follows its joints."""
    return replace(result, positions=result.original, fade=np.zeros_like(np.asarray(result.fade)))


def transform_widgets(animation) -> list:
    """Position and quaternion track widgets of every segment of a CharacterAnimation."""
    return [make_track(t) for segment in animation.segments
            for t in transform_tracks(segment["name"], animation.times, segment["positions"],
                                      segment["quaternions"])]


def weight_widgets(animation) -> list:
    """Morph-weight track widgets (two per segment) of a CharacterAnimation."""
    return [make_track(t) for segment in animation.segments
            for t in morph_weight_tracks(segment["name"], animation.times, segment["weights"])]


def show_still(view, animation, frame_camera: bool, window=None):
    """First keyframe as the still pose (right before playing, and without a kernel);
    the camera framed on the keyframes inside ``window`` (first, stop) frames."""
    view.place({s["name"]: (s["positions"][0], s["quaternions"][0]) for s in animation.segments})
    view.set_weights({s["name"]: s["weights"][0] for s in animation.segments})
    if frame_camera:
        frames = np.asarray(animation.frames)
        keep = (np.ones(len(frames), bool) if window is None
                else (frames >= window[0]) & (frames < window[1]))
        keep = keep if keep.any() else np.ones(len(frames), bool)
        view.stage.frame(np.concatenate([s["positions"][keep] for s in animation.segments]))


class MeshPanel(Panel):
    key = "mesh"
    title = "7. Deform the character's mesh"
    explanation = ("Each of the 16 body parts follows its bone: the distal half slides so the limb "
                   "stretches with the motion, and it swells along its normals.<br>The swelling grows "
                   "down the selected limb, MS_i = B + i * F: F (1.2 to 3.3 looks right) sets how fast.")
    requires = ("workbench.mesh.character", "workbench.mesh.deform", "workbench.mesh.animation")

    def build(self):
        deform = stage("workbench.mesh.deform")
        low, high = getattr(deform, "EXPANSION_RANGE", (1.2, 3.3))
        self.expansion = self.bound("expansion", widgets.FloatSlider(
            min=low, max=high, step=0.05, description="F", continuous_update=False, readout_format=".2f"))
        self.deformed_view = MeshView(460, 420, "Deformed (the result)")
        self.rest_view = MeshView(460, 420, "Undeformed (the original motion)", colour=COLOURS["rest"])
        self.character = None
        self._clip = None
        self._transforms = None
        self.state.observe(lambda _: self.run(self.update), ["result"])
        self.state.observe(lambda _: self.run(self.reweight), ["expansion"])
        return [self.expansion, widgets.HBox([self.deformed_view.widget, self.rest_view.widget])]

    def locked_reason(self):
        return None if self.state.result is not None else "exaggerate a clip first"

    def _animation(self, result):
        deform = stage("workbench.mesh.deform")
        animation = stage("workbench.mesh.animation")
        deformed = deform.deform(self.character, result, self.state.body_map, expansion=self.state.expansion)
        return deformed, animation.character_animation(self.character, deformed, max_fps=30.0)

    def update(self):
        """A new result: (re)build the character when the clip changed, send all tracks."""
        state = self.state
        if state.result is None or state.clip is None:
            return None
        from workbench.motion.kinematics import rest_positions

        if self._clip is not state.clip:
            self.character = stage("workbench.mesh.character").build_character(
                state.clip.skeleton, state.body_map, rest_positions(state.clip.skeleton),
                float(state.clip.unit_scale))
            self._clip = None
        deformed, animation = self._animation(state.result)
        new_character = self._clip is not state.clip
        if new_character:  # geometry and morph targets: once per character
            for view in (self.deformed_view, self.rest_view):
                view.build(animation.segments)
            self._clip = state.clip
        self._duration = animation.duration
        self._transforms = transform_widgets(animation)
        self.deformed_view.animate_tracks(self._transforms + weight_widgets(animation), self._duration)
        show_still(self.deformed_view, animation, new_character, state.result.window)
        if new_character:  # the undeformed character depends on the clip alone
            _, rest = self._animation(undeformed(state.result))
            self.rest_view.animate_tracks(transform_widgets(rest) + weight_widgets(rest), rest.duration)
            show_still(self.rest_view, rest, True, state.result.window)
        self.say(f"Character of {len(self.character.segments)} segments; F = {state.expansion:.2f}, "
                 f"MS along {deformed.group}: "
                 f"{np.round(deformed.mesh_scale[deformed.hierarchy >= 0], 2).tolist()}")
        return deformed

    def reweight(self):
        """F changed: only the morph weights change; reuse the transform tracks."""
        if self._transforms is None or self.state.result is None:
            return None
        deformed, animation = self._animation(self.state.result)
        self.deformed_view.animate_tracks(self._transforms + weight_widgets(animation), self._duration)
        return deformed
