"""Mesh: the 16-segment character deformed by the result (stretched along the
bones, thickened by MS_i = magnitude + i * F), next to the undeformed one.

The geometry and the two morph targets of every segment go to the browser once
(``MeshView.build``); the motion is keyframe tracks: each segment's position and
quaternion, and the two morph weights. Moving the F slider only changes the
girth weights, so only new weight tracks are sent: the transform tracks are
reused.
"""

from __future__ import annotations

import ipywidgets as widgets
import numpy as np

from workbench.ui.panels.base import Panel, stage
from workbench.ui.tracks import keyframe_indices, morph_weight_tracks, transform_tracks
from workbench.ui.view3d import COLOURS, MeshView, make_track


def segment_geometry(character, morphs, unit_scale: float) -> list[dict]:
    """Per segment: vertices, normals, faces and the two morph targets as absolute
    positions (three.js r97 form), in metres."""
    out = []
    for index, segment in enumerate(character.segments):
        base = np.asarray(segment.vertices) * unit_scale
        out.append({"name": segment.name, "vertices": base, "normals": segment.normals, "faces": segment.faces,
                    "morph_targets": [base + morphs.length[index] * unit_scale,
                                      base + morphs.girth[index] * unit_scale]})
    return out


class MeshPanel(Panel):
    key = "mesh"
    title = "7. Deform the character's mesh"
    explanation = ("Each of the 16 body parts follows its bone: the distal half slides so the limb "
                   "stretches with the motion, and it swells along its normals.<br>The swelling grows "
                   "down the selected limb, MS_i = B + i * F: F (1.2 to 3.3 looks right) sets how fast.")
    requires = ("workbench.mesh.character", "workbench.mesh.deform")

    def build(self):
        deform = stage("workbench.mesh.deform")
        low, high = getattr(deform, "EXPANSION_RANGE", (1.2, 3.3))
        self.expansion = self.bound("expansion", widgets.FloatSlider(
            min=low, max=high, step=0.05, description="F", continuous_update=False, readout_format=".2f"))
        self.deformed_view = MeshView(460, 420, "Deformed (the result)")
        self.rest_view = MeshView(460, 420, "Undeformed (the original motion)", colour=COLOURS["rest"])
        self.character = None
        self._transforms = None
        self.state.observe(lambda _: self.run(self.update), ["result"])
        self.state.observe(lambda _: self.run(self.reweight), ["expansion"])
        return [self.expansion, widgets.HBox([self.deformed_view.widget, self.rest_view.widget])]

    def locked_reason(self):
        return None if self.state.result is not None else "exaggerate a clip first"

    def _keyframes(self, n_frames, frame_time):
        return keyframe_indices(n_frames, frame_time, 30.0)

    def update(self):
        """A new result: (re)build the character when the clip changed, send all tracks."""
        state = self.state
        if state.result is None or state.clip is None:
            return None
        character_module = stage("workbench.mesh.character")
        deform = stage("workbench.mesh.deform")
        from workbench.motion.kinematics import rest_positions

        scale = float(state.clip.unit_scale)
        if self.character is None or getattr(self, "_clip", None) is not state.clip:
            self.character = character_module.build_character(
                state.clip.skeleton, state.body_map, rest_positions(state.clip.skeleton), scale)
            self._clip = state.clip
            self._geometry_sent = False
        result = state.result
        deformed = deform.deform(self.character, result, state.body_map, expansion=state.expansion)
        morphs = deform.morph_targets(self.character, deformed)
        if not self._geometry_sent:
            geometry = segment_geometry(self.character, morphs, scale)
            self.deformed_view.build(geometry)
            self.rest_view.build(geometry)
            self._geometry_sent = True
        keep = self._keyframes(deformed.n_frames, deformed.frame_time)
        times = keep * deformed.frame_time
        self._times, self._keep, self._duration = times, keep, float(times[-1])
        quaternions = deformed.quaternions()[keep]
        translations = deformed.translations[keep] * scale
        self._transforms = [make_track(t) for index, name in enumerate(self.character.names)
                            for t in transform_tracks(name, times, translations[:, index], quaternions[:, index])]
        self.deformed_view.animate_tracks(self._transforms + self._weight_tracks(morphs), self._duration)
        # The undeformed character: the original motion, limbs only stretched to span their joints.
        rotations, origins, lengths = deform.segment_frames(self.character, np.asarray(result.original))
        rest = deform.rotation_quaternions(rotations)[keep]
        stretch = lengths[keep] / self.character.rest_lengths[None, :] - 1.0
        rest_tracks = []
        for index, name in enumerate(self.character.names):
            rest_tracks += transform_tracks(name, times, origins[keep][:, index] * scale, rest[:, index])
            rest_tracks += morph_weight_tracks(name, times, np.stack(
                [stretch[:, index], np.zeros(len(keep))], axis=1))
        self.rest_view.animate_tracks([make_track(t) for t in rest_tracks], self._duration)
        self.say(f"Character of {len(self.character.segments)} segments; F = {state.expansion:.2f}, "
                 f"MS along {deformed.group}: {np.round(deformed.mesh_scale[deformed.hierarchy >= 0], 2).tolist()}")
        return deformed

    def _weight_tracks(self, morphs):
        weights = morphs.weights[self._keep]                   # (K, S, 2)
        return [make_track(t) for index, name in enumerate(morphs.names)
                for t in morph_weight_tracks(name, self._times, weights[:, index])]

    def reweight(self):
        """F changed: only the morph weights change; reuse the transform tracks."""
        state = self.state
        if self._transforms is None or state.result is None:
            return None
        deform = stage("workbench.mesh.deform")
        deformed = deform.deform(self.character, state.result, state.body_map, expansion=state.expansion)
        morphs = deform.morph_targets(self.character, deformed)
        self.deformed_view.animate_tracks(self._transforms + self._weight_tracks(morphs), self._duration)
        return morphs
