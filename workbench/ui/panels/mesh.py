"""Mesh: the 16-segment character deformed by the result (stretched along the
bones, thickened by MS_i = magnitude + i * F), next to the undeformed one.

The geometry and the two morph targets of every segment go to the browser once
(``MeshView.build``); the motion is keyframe tracks: each segment's position and
quaternion, and the two morph weights. The girth weight MS_i * fade_t * L_t / L0_t
is shown as the F-free curve fade_t * L_t / L0_t in the track and the constant
MS_i = B + i * F folded into the girth target (``MeshView.scale_target``), so the
picture is still base + w1 * length + w2 * girth of ``workbench.mesh.deform``.
Moving the F slider then sends one target array per segment whose MS_i changed
(i >= 1 of the group) and nothing else: no new track, clip or action, so the
browser has no animation to rebuild and a paused view stays on its frame.
"""

from __future__ import annotations

from dataclasses import replace

import ipywidgets as widgets
import numpy as np

from workbench.mesh.animation import MORPH_TARGET_NAMES, character_animation
from workbench.mesh.deform import EXPANSION_RANGE, mesh_scale
from workbench.pipeline import core as pipeline
from workbench.ui.pagegirth import GirthInPage
from workbench.ui.panels.base import Panel
from workbench.ui.panels.exaggerate import session_clip
from workbench.ui.tracks import morph_weight_tracks, transform_tracks
from workbench.ui.playhead import Playhead
from workbench.ui.view3d import COLORS, MeshView, make_track


def undeformed(result):
    """The original motion as a result with no exaggeration (fade 0): the mesh
    only follows its joints."""
    return replace(result, positions=result.original, fade=np.zeros_like(np.asarray(result.fade)))


def transform_widgets(animation) -> list:
    """Position and quaternion track widgets of every segment of a CharacterAnimation."""
    return [make_track(t) for segment in animation.segments
            for t in transform_tracks(segment["name"], animation.times, segment["positions"],
                                      segment["quaternions"])]


#: index of the girth target among a segment's morph targets
GIRTH = MORPH_TARGET_NAMES.index("girth")
MAIN_SIZE = (640, 480)  # the result: the main view
REST_SIZE = (440, 330)  # the original motion, beside it


def girth_form(deformed, frames):
    """The girth weight split into an F-free curve and a constant per segment.

    ``curves[k, s] * factors[s]`` equals ``morph_targets(...).weights[frames[k], s, 1]``
    (MS_s * fade * L / L0): the curve is fade * L / L0 inside the group, 0 outside;
    the factor is MS_s inside the group, 1 outside (where the weight is 0).

    Returns
    -------
    curves : array, shape (K, S)
    factors : array, shape (S,)
    """
    inside = np.asarray(deformed.hierarchy) >= 0
    curves = np.where(inside[None, :], deformed.fade[:, None] * deformed.ratio, 0.0)[np.asarray(frames)]
    return curves, np.where(inside, deformed.mesh_scale, 1.0)


def view_weights(animation, curves=None) -> dict:
    """name -> (K, 2) weights as the view plays them: the length weight, and the
    girth curve of ``girth_form`` (the animation's own weights when ``curves`` is None)."""
    out = {}
    for k, segment in enumerate(animation.segments):
        weights = np.array(segment["weights"], dtype=np.float32)
        if curves is not None:
            weights[:, GIRTH] = curves[:, k]
        out[segment["name"]] = weights
    return out


def weight_widgets(animation, weights=None) -> list:
    """Morph-weight track widgets (two per segment) of a CharacterAnimation;
    ``weights`` (from ``view_weights``) replaces the animation's own."""
    weights = view_weights(animation) if weights is None else weights
    return [make_track(t) for segment in animation.segments
            for t in morph_weight_tracks(segment["name"], animation.times, weights[segment["name"]])]


def show_still(view, animation, frame_camera: bool, window=None, weights=None):
    """First keyframe as the still pose (right before playing, and without a kernel);
    the camera framed on the keyframes inside ``window`` (first, stop) frames."""
    weights = view_weights(animation) if weights is None else weights
    view.place({s["name"]: (s["positions"][0], s["quaternions"][0]) for s in animation.segments})
    view.set_weights({name: w[0] for name, w in weights.items()})
    if frame_camera:
        frames = np.asarray(animation.frames)
        keep = (np.ones(len(frames), bool) if window is None
                else (frames >= window[0]) & (frames < window[1]))
        keep = keep if keep.any() else np.ones(len(frames), bool)
        view.stage.frame(np.concatenate([s["positions"][keep] for s in animation.segments]))


class MeshPanel(Panel):
    key = "mesh"
    title = "7. Deform the character's mesh"
    explanation = ("Each of the 16 body parts follows its bone: the limb stretches as it speeds up "
                   "and swells towards its end (the paper's MS_i = B + i &middot; F).<br>"
                   "<details><summary>More: the expansion factor F, and squash and stretch</summary>"
                   "F, the expansion factor (1.2 to 3.3 looks right), sets how fast the swelling grows "
                   "towards the hand or foot. Unlike squash and stretch, the volume is not kept: the "
                   "limb gets thicker as it gets longer.</details>")

    def build(self):
        low, high = EXPANSION_RANGE
        self.expansion = self.bound("expansion", widgets.FloatSlider(
            min=low, max=high, step=0.05, description="F", continuous_update=False, readout_format=".2f"))
        # The result at 640 x 480 with its controls and the original motion beside it,
        # all under the heading at 1280 x 800.
        self.deformed_view = MeshView(*MAIN_SIZE, "Deformed (the result)")
        self.rest_view = MeshView(*REST_SIZE, "Undeformed (the original motion)", color=COLORS["rest"])
        self.figure8_button = widgets.Button(description="Show the grid of B and F", icon="th",
                                             tooltip="the paper's Figure 8: the deformed limb for three "
                                                     "magnitudes and three expansion factors")
        self.figure8_button.on_click(lambda _: self.run(self.show_figure8))
        self.figure8_box = widgets.VBox([])
        # One playhead for both views: they start, stop and scrub in lockstep.
        self.playhead = Playhead()
        self.playhead.attach(self.deformed_view)
        self.playhead.attach(self.rest_view)
        self.peak_button = widgets.Button(description="Go to the peak", layout={"width": "130px"},
                                          tooltip="the frame where the exaggeration (and the swelling) is strongest")
        self.peak_button.on_click(lambda _: self.run(self.go_to_peak))
        self.controls = widgets.HBox([*self.playhead.widget.children, self.peak_button])
        self.character = None
        self._clip = None
        self._transforms = None
        self._deformed = None
        # F moves the girth in the page on the next frame; the kernel's arrays follow.
        self.girth_in_page = GirthInPage(slider=self.expansion, scene=self.deformed_view.stage.scene)
        self.state.observe(lambda _: self.when_shown(self.update), ["result"])
        self.state.observe(lambda _: self.when_shown(self.reweight), ["expansion"])
        self.controls.layout.flex_flow, self.controls.layout.width = "row wrap", f"{REST_SIZE[0]}px"
        self.playhead.scrub.layout.width = f"{REST_SIZE[0] - 20}px"
        self.deformed_view.stage.title.layout.display = "none"  # said beside the view
        page = self.deformed_view.page_widget  # the exported page keeps its own title
        page.children = (widgets.HTML(self.deformed_view.stage.title.value), *page.children[1:])
        caption = widgets.HTML("<b style='font-size:17px'>Left: deformed (the result)</b>")
        beside = widgets.VBox([caption, self.expansion, self.controls, self.rest_view.widget])
        return [widgets.HBox([self.deformed_view.widget, beside], layout={"flex_flow": "row wrap"}),
                widgets.HTML("<div style='font-size:16px;margin-top:8px'><b>Magnitude and expansion "
                             "together</b> (the paper's Figure 8): the limb at the peak of the "
                             "exaggeration, B down the rows, F across the columns, over the "
                             "undeformed limb in grey.</div>"),
                self.figure8_button, self.figure8_box]

    def show_figure8(self):
        """Draw the grid of magnitudes x expansion factors for the session's order."""
        from workbench.ui.figure8 import figure8_grid, limb_outlines

        self.flush()  # the character is built once the step is shown; the grid needs it now
        state = self.state
        if state.result is None or self.character is None:
            raise ValueError("exaggerate a clip first: the grid shows the exaggerated limb")

        def exaggerate(magnitude):
            order = pipeline.make_order(state.order_group, magnitude, state.order_start, state.order_duration,
                                        state.method)
            return pipeline.exaggerate_clip(state.clip_positions, float(state.clip.frame_time), state.body_map,
                                            order, state.method)

        cells = limb_outlines(self.character, state.body_map, exaggerate,
                              unit_scale=float(state.clip.unit_scale))
        self.figure8_box.children = (figure8_grid(cells),)
        return cells

    def peak_time(self) -> float | None:
        """Seconds into the clip where the result's fade (so the swelling) peaks."""
        result = self.state.result
        if result is None:
            return None
        return float(np.argmax(np.asarray(result.fade)) * float(result.frame_time))

    def go_to_peak(self) -> float | None:
        """Hold both views on the frame where the exaggeration is strongest."""
        seconds = self.peak_time()
        if seconds is None:
            return None
        self.playhead.pause()
        return self.playhead.seek(seconds)

    def locked_reason(self):
        return None if self.state.result is not None else "exaggerate a clip first"

    def _animation(self, result):
        deformed = pipeline.deform_character(self.character, result, session_clip(self.state),
                                             expansion=self.state.expansion)
        return deformed, character_animation(self.character, deformed)

    def update(self):
        """A new (final) result: (re)build the character when the clip changed, send all tracks."""
        state = self.state
        if state.result is None or state.clip is None:
            return None
        if self._clip is not state.clip:
            self.character = pipeline.clip_character(session_clip(state))
            self._clip = None
        deformed, animation = self._animation(state.result)
        new_character = self._clip is not state.clip
        if new_character:  # geometry and morph targets: once per character
            for view in (self.deformed_view, self.rest_view):
                view.build(animation.segments)
            self._clip = state.clip
        self._duration = animation.duration
        self.playhead.set_duration(animation.duration)
        self._transforms = transform_widgets(animation)
        self._deformed = deformed
        curves, factors = girth_form(deformed, animation.frames)
        weights = view_weights(animation, curves)
        self.deformed_view.scale_target(GIRTH, dict(zip(animation.names, factors)))
        self._follow_in_page(deformed, animation.names)
        self.deformed_view.animate_tracks(self._transforms + weight_widgets(animation, weights), self._duration)
        show_still(self.deformed_view, animation, new_character, state.result.window, weights)
        if new_character:  # the undeformed character depends on the clip alone (girth weight 0)
            _, rest = self._animation(undeformed(state.result))
            self.rest_view.animate_tracks(transform_widgets(rest) + weight_widgets(rest), rest.duration)
            show_still(self.rest_view, rest, True, state.result.window)
        self._say_scale(deformed.mesh_scale)
        return deformed

    def _follow_in_page(self, deformed, names):
        """Tell the page's F script (``GirthInPage``) the segments' girth targets,
        their places in the group and the factors they were sent with."""
        view = self.deformed_view
        with self.girth_in_page.hold_sync():
            self.girth_in_page.targets = [view.meshes[n].geometry.morphAttributes["position"][GIRTH] for n in names]
            self.girth_in_page.bases = [view.meshes[n].geometry.attributes["position"] for n in names]
            self.girth_in_page.steps = [float(i) for i in np.asarray(deformed.hierarchy)]
            self.girth_in_page.magnitude = float(deformed.magnitude)
            self.girth_in_page.factors = self._girth_factors(names)

    def _girth_factors(self, names) -> list:
        """The factor each segment's girth target was last sent with, as the page holds it."""
        return [float(self.deformed_view.target_scales[n][GIRTH]) for n in names]

    def _say_scale(self, mesh_scale):
        deformed = self._deformed
        self.say(f"Character of {len(self.character.segments)} segments; F = {self.state.expansion:.2f}, "
                 f"MS along {deformed.group}: "
                 f"{np.round(mesh_scale[deformed.hierarchy >= 0], 2).tolist()}")

    def reweight(self):
        """F changed: only MS_i = B + i * F changes. The girth targets of the segments
        whose MS_i moved are rescaled in place (one array each); the tracks, the clip
        and the AnimationAction stay, so a playing or paused view keeps its state.
        Returns the new MS (S,) or None before the first result."""
        if self._transforms is None or self.state.result is None:
            return None
        deformed = self._deformed
        scale = mesh_scale(deformed.hierarchy, deformed.magnitude, self.state.expansion)
        factors = np.where(deformed.hierarchy >= 0, scale, 1.0)
        self.deformed_view.scale_target(GIRTH, dict(zip(self.character.names, factors)))
        self.girth_in_page.factors = self._girth_factors(self.character.names)
        self._say_scale(scale)
        return scale
