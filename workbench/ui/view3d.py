"""pythreejs views: a skeleton over its ghost with trails, and the segment character.

Efficiency (the reasons: docs/design.md): a clip is sent to the browser once,
as keyframe tracks (``workbench.ui.tracks``) in one ``AnimationClip`` played by an
``AnimationMixer`` / ``AnimationAction`` there, at the display's rate, with no
kernel round trip per frame. The scene's nodes (spheres, bone cylinders, segment
meshes) share one geometry and one material each and are kept while the skeleton
stays the same, so a new result only sends the keyframes that changed, in place
in the tracks already there (``workbench.ui.pageanimation``); scrubbing sends one number
(``AnimationAction.time``). Cameras get ``aspect = width / height``; OrbitControls
let the user turn the view.

Reading in a class: the result is drawn in dark blue over a light orange ghost
(``workbench.ui.palette``: different hue and lightness), the ghost a little
thicker and half transparent, so where the two coincide it shows as an orange
outline around the blue. The mouse wheel scrolls the page (the orbit controls'
zoom is off, or every pass over a view on the way down would zoom it); the
view's "zoom" buttons move the camera instead, and so does the wheel with
ctrl (cmd on a Mac) held (``workbench.ui.wheel``).
"""

from __future__ import annotations

import ipywidgets as widgets
import numpy as np
import pythreejs as three
from traitlets import CFloat

from workbench.adaptation.camera import frame_points
from workbench.mesh.animation import DEFAULT_MAX_FPS
from workbench.ui import graphics, palette
from workbench.ui.playhead import Playhead, sync_action
from workbench.ui.pageanimation import PageAnimation
from workbench.ui.tracks import look_at_quaternion, skeleton_tracks
from workbench.ui.wheel import WheelZoom

__all__ = ["make_track", "make_clip", "Stage", "SkeletonView", "MeshView"]

_TRACK_TYPES = {"vector": three.VectorKeyframeTrack, "quaternion": three.QuaternionKeyframeTrack,
                "number": three.NumberKeyframeTrack}
COLORS = {"x": palette.FIGURE, "o": palette.GHOST, "trail_x": palette.FIGURE_TRAIL,
          "trail_o": palette.GHOST_TRAIL, "mesh": palette.MESH, "rest": palette.REST}
GHOST_OPACITY = 0.5
GHOST_THICKNESS = 1.4  # ghost radius / figure radius: an outline where the two coincide
ZOOM_STEP = 1.25


def make_track(track: dict):
    """A pythreejs keyframe track from a ``workbench.ui.tracks`` dict."""
    return _TRACK_TYPES[track["kind"]](name=track["name"], times=track["times"],
                                       values=track["values"])


def make_clip(tracks, duration: float, name: str = "clip"):
    return three.AnimationClip(name=name, tracks=[make_track(t) for t in tracks],
                               duration=float(max(duration, 1e-3)))


class PlayingAction(three.AnimationAction):
    """An AnimationAction whose ``time`` the kernel does not echo back.

    A running action sends its time to the kernel on every frame the browser
    draws; ipywidgets 8 answers each update with an echo of the value, and the
    browser applies the echo of its latest message when it arrives, a round
    trip late, so the animation would fall back by that much again and again
    and play slower than the wall clock. Without the echo the browser's time
    advances with the wall clock, which is what the playhead's clip-time
    arithmetic (``workbench.ui.playhead``) relies on.
    """

    time = CFloat(0.0, help="clip time in seconds").tag(sync=True, echo_update=False)


class Stage:
    """Scene, lit camera with the right aspect, OrbitControls, renderer, floor grid."""

    def __init__(self, width: int = 640, height: int = 480, title: str = ""):
        self.width, self.height = int(width), int(height)
        key_light = three.DirectionalLight(color="white", position=[3, 5, 4], intensity=0.7)
        self.camera = three.PerspectiveCamera(position=[0.0, 1.2, 4.0], fov=40,
                                              aspect=self.width / self.height, near=0.05, far=200,
                                              children=[key_light])
        self.root = three.Group(name="root")
        self.grid = three.GridHelper(size=10, divisions=20, colorCenterLine="#888888",
                                     colorGrid="#dddddd")
        # OrbitControls start orbiting the origin whatever their target says (the
        # target is not applied when the view is created, in JupyterLab as in a
        # standalone page), so the world is moved instead: ``world.position`` is
        # minus the center of view and the controls orbit (0, 0, 0).
        self.world = three.Group(children=[self.root, self.grid])
        self.offset = np.zeros(3)
        self.scene = three.Scene(children=[self.world, self.camera,
                                           three.AmbientLight(color="#ffffff", intensity=0.5)],
                                 background="#f8f9fa")
        self.controls = three.OrbitControls(controlling=self.camera, target=[0.0, 0.0, 0.0],
                                            enableZoom=False)
        self.renderer = graphics.register(three.Renderer(camera=self.camera, scene=self.scene,
                                                         controls=[self.controls], width=self.width,
                                                         height=self.height))
        # Off the screen (scrolled away, a hidden step) its views skip their frames.
        self.draw_when_seen = graphics.DrawWhenSeen(renderers=[self.renderer])
        self.title = widgets.HTML(f"<b style='font-size:17px'>{title}</b>")
        self.zoom_in = widgets.Button(description="zoom in",
                                      tooltip="move the camera closer (or ctrl + wheel)",
                                      layout={"width": "90px"})
        self.zoom_out = widgets.Button(description="zoom out",
                                       tooltip="move the camera away (or ctrl + wheel)",
                                       layout={"width": "90px"})
        self.zoom_in.on_click(lambda _: self.zoom(1 / ZOOM_STEP))
        self.zoom_out.on_click(lambda _: self.zoom(ZOOM_STEP))
        # ctrl/cmd + wheel over the view zooms too; a plain wheel scrolls the page.
        self.wheel = WheelZoom(self.zoom)
        self.zoom_buttons = widgets.HBox([self.zoom_in, self.zoom_out, self.wheel])
        self.mixer = None
        self.action = None
        self._page_animation = None  # made on demand: ``page_animation``

    def look(self, position, target, up=(0.0, 1.0, 0.0), fov: float | None = None, view=None):
        """Place the camera (meters) and aim the orbit controls at ``target``.
        ``view`` is a (camera, controls, renderer) from ``add_view`` (default: the main one)."""
        position, target = np.asarray(position, dtype=np.float64), np.asarray(target, dtype=np.float64)
        if view is None:
            camera, controls = self.camera, self.controls
            self.offset = target.copy()
            self.world.position = tuple(float(v) for v in -target)
        else:
            camera, controls = view[:2]
        # The orientation is set here too, so the view is right before the orbit
        # controls first run (and in a page without a kernel).
        with camera.hold_sync():
            camera.position = tuple(float(v) for v in position - self.offset)
            camera.up = tuple(float(v) for v in up)
            camera.quaternion = tuple(float(v) for v in look_at_quaternion(position, target, up))
            if fov is not None:
                camera.fov = float(fov)
        controls.target = tuple(float(v) for v in target - self.offset)

    def add_view(self, width: int, height: int):
        """Another camera and renderer on the same scene: the clip is not sent
        again. Returns (camera, controls, renderer)."""
        light = three.DirectionalLight(color="white", position=[3, 5, 4], intensity=0.7)
        camera = three.PerspectiveCamera(position=[0.0, 1.2, 4.0], fov=40, aspect=width / height,
                                         near=0.05, far=200, children=[light])
        controls = three.OrbitControls(controlling=camera, target=[0.0, 0.0, 0.0], enableZoom=False)
        renderer = graphics.register(three.Renderer(camera=camera, scene=self.scene, controls=[controls],
                                                    width=int(width), height=int(height)))
        self.draw_when_seen.add(renderer)
        return camera, controls, renderer

    def zoom(self, factor: float, view=None):
        """Move the camera ``factor`` times its distance from the orbit target."""
        camera, controls = (self.camera, self.controls) if view is None else view[:2]
        target = np.asarray(controls.target, dtype=np.float64)
        position = np.asarray(camera.position, dtype=np.float64)
        camera.position = tuple(float(v) for v in target + (position - target) * float(factor))

    def frame(self, points, direction=(0.3, 0.25, 1.0), margin: float = 0.08):
        """Look at ``points`` (..., 3), metres, from ``direction`` (towards the camera),
        as close as keeps every one of them inside the picture (this view's fov
        and aspect): pass every frame's joints to keep the whole motion in view."""
        direction = np.asarray(direction, dtype=np.float64)
        placement = frame_points(points, -direction, (0.0, 1.0, 0.0), fov_deg=float(self.camera.fov),
                                 aspect=self.width / self.height, margin=margin, near=0.1)
        self.look(placement.position, placement.target, placement.up)

    def page_animation(self):
        """The page script that keeps this stage's animation right in the page
        (``workbench.ui.pageanimation``), made at the first call (once there is
        a mixer): call it when the user plays, pauses or changes keyframes,
        not while a new view's models are being made."""
        if self._page_animation is None and self.mixer is not None:
            self._page_animation = PageAnimation(mixer=self.mixer)
        return self._page_animation

    def play_clip(self, clip):
        """Replace the animation with ``clip`` (the nodes stay), returning the new action."""
        if self.action is not None:
            self.action.stop()
        if self.mixer is None:
            self.mixer = three.AnimationMixer(rootObject=self.root)
        self.action = PlayingAction(mixer=self.mixer, clip=clip, localRoot=self.root)
        return self.action


class SkeletonView:
    """The exaggerated skeleton (blue) over the original (orange ghost), with trails.

    ``show(positions, frame_time, parents, ghost=..., trail_points=...)`` sends the
    whole clip as tracks; ``seek(seconds)`` scrubs; ``play()`` / ``pause()``.
    ``widget`` is the notebook's view (Play, Pause, time scrub), ``page_widget``
    the same scene for a page without a kernel (the action's own buttons).
    """

    def __init__(self, width: int = 640, height: int = 480, title: str = "",
                 joint_radius: float = 0.035, bone_radius: float = 0.024):
        self.stage = Stage(width, height, title)
        self._geometry = {}
        for prefix, scale in (("x", 1.0), ("o", GHOST_THICKNESS)):
            self._geometry[prefix] = (
                three.SphereGeometry(radius=joint_radius * scale, widthSegments=12, heightSegments=8),
                three.CylinderGeometry(radiusTop=bone_radius * scale, radiusBottom=bone_radius * scale,
                                       height=1.0, radialSegments=10))
        # Drawing order: the ghost first, writing no depth, then the figure over
        # it (both in three.js's transparent pass, ordered by renderOrder), so the
        # figure is never tinted by the ghost and the ghost shows around it.
        self._materials = {
            "x": three.MeshStandardMaterial(color=COLORS["x"], roughness=0.6, metalness=0.0, transparent=True,
                                            opacity=1.0),
            "o": three.MeshStandardMaterial(color=COLORS["o"], roughness=0.8, metalness=0.0, transparent=True,
                                            opacity=GHOST_OPACITY, depthWrite=False)}
        self._parents = None
        self._track_widgets: dict = {}  # track name -> (times, values, widget) last sent
        self._trails: dict = {}  # (prefix, point) -> Line whose positions are updated in place
        self.duration = 0.0
        self.still_time = 0.0
        self.tracks: list[dict] = []
        # Play, Pause and the time slider are the playhead's (one per step: a
        # step with several views gives them the same one, ``use_playhead``).
        self.playhead = None
        self.use_playhead(Playhead())
        # One set of controls each: in the notebook the playhead's Play / Pause
        # and time slider; ``page_widget``, for a standalone page without a
        # kernel, the AnimationAction's own play / pause / stop / loop view.
        self.action_box = widgets.HBox([])
        self.controls = widgets.HBox([self.play_button, self.pause_button, self.scrub])
        # The controls wrap within the view's width, so a step's own controls fit beside
        # the view at 1280 x 800 instead of dropping under it.
        self.widget = widgets.VBox([self.stage.title, self.stage.renderer,
                                    widgets.HBox([self.controls, self.stage.zoom_buttons],
                                                 layout={"flex_flow": "row wrap", "width": f"{width}px"})])
        self.page_widget = widgets.VBox([self.stage.title, self.stage.renderer, self.action_box])

    def use_playhead(self, playhead) -> None:
        """Follow ``playhead`` (its buttons and slider become this view's)."""
        if self.playhead is not None and self in self.playhead.views:
            self.playhead.views.remove(self)
        self.play_button, self.pause_button = playhead.play_button, playhead.pause_button
        self.scrub = playhead.scrub
        playhead.attach(self)

    def _nodes(self, prefix: str, parents) -> list:
        material = self._materials[prefix]
        sphere, cylinder = self._geometry[prefix]
        order = 2 if prefix == "x" else 1
        nodes = [three.Mesh(sphere, material, name=f"{prefix}j{i}", renderOrder=order)
                 for i in range(len(parents))]
        for child in np.flatnonzero(np.asarray(parents) >= 0):
            body = three.Mesh(cylinder, material, position=[0.0, 0.5, 0.0], renderOrder=order)
            nodes.append(three.Group(name=f"{prefix}b{child}", children=[body]))
        return nodes

    def _trail(self, key, path, color):
        """The trail of one point: a Line kept from one result to the next, whose
        positions are replaced in place (one array message) when they change."""
        path = np.ascontiguousarray(path, dtype=np.float32)
        line = self._trails.get(key)
        if line is not None:
            attribute = line.geometry.attributes["position"]
            if attribute.array.shape == path.shape:
                if not np.array_equal(attribute.array, path):
                    attribute.array = path
                return line
        geometry = three.BufferGeometry(attributes={"position": three.BufferAttribute(path)})
        line = three.Line(geometry, three.LineBasicMaterial(color=color, linewidth=2))
        self._trails[key] = line
        return line

    def _track_widget(self, track: dict, batch: list | None):
        """The widget of a track dict and whether its keyframes changed: the
        widget already in the browser when they are the same; in place (a
        ``batch`` list, not None), that widget given the new arrays: new times
        are sent by the widget, new values on the same times are not but are
        appended to ``batch`` as (widget, values), for one message to the page
        script; else a new widget."""
        cached = self._track_widgets.get(track["name"])
        if cached is not None:
            times, values, widget = cached
            same_times = np.array_equal(times, track["times"])
            if same_times and np.array_equal(values, track["values"]):
                return widget, False
            if batch is not None:
                with widget.hold_sync():
                    if not same_times:
                        widget.times = track["times"]
                    widget.values = track["values"]
                    if same_times and len(values) == len(track["values"]):
                        # the kernel's widget holds them (exports, the stored notebook) and the
                        # page gets them with the others in one message: not sent on their own
                        widget._states_to_send.discard("values")
                        batch.append((widget, track["values"]))
                self._track_widgets[track["name"]] = (track["times"], track["values"], widget)
                return widget, True
        widget = make_track(track)
        self._track_widgets[track["name"]] = (track["times"], track["values"], widget)
        return widget, True

    def show(self, positions, frame_time: float, parents, *, ghost=None, trail_points=(),
             max_fps: float | None = DEFAULT_MAX_FPS, frame_camera: bool | None = None, window=None,
             still_time: float = 0.0):
        """Send a clip: ``positions`` and ``ghost`` (F, P, 3) in meters.

        Only what changed goes to the browser: the nodes are kept while the
        skeleton is the same, a keyframe track whose keyframes did not change
        is the widget already there, and a trail's positions are replaced in
        place. While the tracks (names and duration) stay the same, as on a
        new order for the same clip, the changed tracks get their new arrays in
        place (all of them in one binary message to the page script,
        ``workbench.ui.pageanimation``) and the action plays on, at its own
        time: no new clip, action or node message.
        Otherwise a new clip and action are made, from the unchanged track
        widgets and new ones; the new action starts at the
        playhead's time, playing if it was (no jump back to frame 0); the first
        clip a view shows puts a held playhead at ``still_time`` seconds, and
        the still picture is that pose, set as the nodes' own transforms too
        (right in a page without a kernel). The camera is framed on a new
        skeleton or ghost (``frame_camera`` forces it either way), so that
        every joint of every frame of ``window`` (first, stop), default the
        whole clip, is seen.
        """
        parents = np.asarray(parents, dtype=np.int64)
        positions = np.asarray(positions, dtype=np.float64)
        stage = self.stage
        changed = self._parents is None or not np.array_equal(parents, self._parents)
        if changed:
            # the ghost first: drawn before the figure whether or not the renderer sorts
            stage.root.children = tuple(self._nodes("o", parents) + self._nodes("x", parents))
            self._parents = parents
            self._track_widgets, self._trails = {}, {}
        description = skeleton_tracks(positions, frame_time, parents, prefix="x", max_fps=max_fps)
        tracks = list(description["tracks"])
        if ghost is not None:
            ghost = np.asarray(ghost, dtype=np.float64)
            tracks += skeleton_tracks(ghost, frame_time, parents, prefix="o", max_fps=max_fps)["tracks"]
        duration = description["duration"]
        # The same tracks (names, in order) over the same duration: the action in
        # the page plays on and its tracks take the new keyframes (PageAnimation).
        same_tracks = (not changed and stage.action is not None and duration == self.duration
                       and [t["name"] for t in tracks] == [t["name"] for t in self.tracks])
        script = stage.page_animation() if same_tracks else None
        in_place = same_tracks and script.running  # the page's script points the action at them
        track_widgets, batch = [], [] if in_place else None
        for track in tracks:
            widget, new = self._track_widget(track, batch)
            track_widgets.append(widget)
            changed = changed or (new and track["name"].startswith("o"))
        if batch:
            script.send_keyframes(batch)
        trails = [self._trail(("x", p), positions[:, p], COLORS["trail_x"]) for p in trail_points]
        if ghost is not None:
            trails += [self._trail(("o", p), ghost[:, p], COLORS["trail_o"]) for p in trail_points]
        for node in stage.root.children:
            if node.name.startswith("o"):
                node.visible = ghost is not None
        children = (stage.root, stage.grid, *trails)
        if tuple(stage.world.children) != children:
            stage.world.children = children
        self.tracks = tracks
        self.still_time = float(still_time)
        if not in_place:
            if self.duration == 0.0:
                # the first clip: its still pose is what shows before the animation runs; later
                # clips play at once (each node set here would send its matrix back, ~100 messages)
                self._pose(self.tracks, still_time)
            clip = three.AnimationClip(name="clip", tracks=track_widgets, duration=float(max(duration, 1e-3)))
            self.action_box.children = (stage.play_clip(clip),)
            first_clip = self.duration == 0.0
            if duration != self.duration or self.playhead.duration != duration:
                self.duration = duration
                self.playhead.set_duration(duration)
            if first_clip and still_time and not self.playhead.playing:
                self.playhead.seek(still_time)
            self.playhead.sync(self)
        if frame_camera or (frame_camera is None and changed):
            both = positions if ghost is None else np.concatenate([positions, ghost], axis=1)
            first, stop = (0, len(both)) if window is None else (int(window[0]), int(window[1]))
            stage.frame(both[first:stop] if stop > first else both)
        return stage.action

    def set_still_pose(self, seconds: float | None = None) -> None:
        """The nodes' own transforms to the current clip's pose at ``seconds``
        (default the ``still_time`` of the last ``show``): what a page without a
        kernel shows before its Play is pressed. Call before writing such a page."""
        if self.tracks:
            self._pose(self.tracks, self.still_time if seconds is None else seconds)

    def _pose(self, tracks, seconds: float = 0.0):
        """Put every node at its keyframe nearest ``seconds``, so the still picture
        is right before the animation runs (and in a page without a kernel)."""
        nodes = {node.name: node for node in self.stage.root.children}
        poses: dict = {}
        for track in tracks:
            name, prop = track["name"].split(".", 1)
            width = 4 if track["kind"] == "quaternion" else 3
            times = np.asarray(track["times"], dtype=np.float64)
            k = int(np.argmin(np.abs(times - float(seconds)))) if times.size else 0
            values = np.asarray(track["values"], dtype=np.float64)[k * width:(k + 1) * width]
            poses.setdefault(name, {})[prop] = tuple(float(v) for v in values)
        for name, values in poses.items():
            with nodes[name].hold_sync():
                for prop, value in values.items():
                    setattr(nodes[name], prop, value)

    def sync_to(self, playing: bool, seconds: float) -> None:
        """Called by the playhead: the action at ``seconds``, running or held."""
        if self.stage.action is not None:
            sync_action(self.stage.action, playing, min(max(seconds, 0.0), self.duration))

    def play(self):
        self.playhead.play()

    def pause(self):
        self.playhead.pause()

    def seek(self, seconds: float):
        """Show the frame at ``seconds`` (every view of the playhead)."""
        self.playhead.seek(seconds)


class MeshView:
    """Segment meshes with two morph targets each, placed and weighted by tracks.

    ``build(segments)`` sends the geometry once: every segment is a dict with
    ``name``, ``vertices`` (V, 3), ``faces`` (T, 3), ``normals`` (V, 3) and optional
    ``morph_targets`` (list of absolute (V, 3) positions, three.js r97's form).
    ``animate(tracks, duration)`` sends transforms and weights as keyframe tracks;
    ``set_weights(name -> (M,))`` sets the still pose's influences (a few numbers);
    ``scale_target(index, name -> factor)`` rescales one morph target about the
    base (``base + factor * (target - base)``) without touching the animation.

    Why rescale a target rather than resend its weights: a three.js
    AnimationAction samples its tracks through interpolants made when the action
    is made, so new track values only show through a new clip and a new action
    (34 new widget models for 16 segments, ~300 ms in the browser), and a new
    action also loses the play / pause state. A target's positions are one
    BufferAttribute array, updated in place on the GPU: a weight that is a
    constant factor times an animated curve (the girth, MS_i * fade * L / L0) is
    sent as the curve in the track and the factor in the target.
    """

    def __init__(self, width: int = 400, height: int = 360, title: str = "", color: str = COLORS["mesh"]):
        self.stage = Stage(width, height, title)
        self.color = color
        self.meshes: dict = {}
        self._targets: dict = {}  # name -> (base (V, 3), [built target - base (V, 3)] per target)
        self.target_scales: dict = {}  # name -> [factor per target], as shown in the browser
        self.duration = 0.0
        self.playhead = None  # set by Playhead.attach: a new action starts at its time
        # In the notebook, Play / Pause and the time are the step's playhead (beside the
        # view); a standalone page without a kernel plays through the AnimationAction's
        # own buttons instead, and has no zoom buttons (they would need the kernel).
        self.action_box = widgets.HBox([])
        self.widget = widgets.VBox([self.stage.title, self.stage.renderer, self.stage.zoom_buttons])
        self.page_widget = widgets.VBox([self.stage.title, self.stage.renderer, self.action_box])

    def build(self, segments):
        material = three.MeshStandardMaterial(color=self.color, roughness=0.55, morphTargets=True,
                                              side="DoubleSide")
        meshes, self._targets, self.target_scales = {}, {}, {}
        for segment in segments:
            attributes = {
                "position": three.BufferAttribute(np.asarray(segment["vertices"], dtype=np.float32)),
                "normal": three.BufferAttribute(np.asarray(segment["normals"], dtype=np.float32)),
                "index": three.BufferAttribute(np.asarray(segment["faces"], dtype=np.uint32).ravel())}
            targets = [three.BufferAttribute(np.asarray(t, dtype=np.float32))
                       for t in segment.get("morph_targets", ())]
            geometry = three.BufferGeometry(attributes=attributes,
                                            morphAttributes={"position": targets} if targets else {})
            mesh = three.Mesh(geometry, material, name=segment["name"],
                              morphTargetInfluences=[0.0] * len(targets))
            meshes[segment["name"]] = mesh
            base = attributes["position"].array
            self._targets[segment["name"]] = (base, [np.asarray(t.array) - base for t in targets])
            self.target_scales[segment["name"]] = [1.0] * len(targets)
        self.meshes = meshes
        self.stage.root.children = tuple(meshes.values())

    def place(self, transforms):
        """Still pose: name -> (position (3,), quaternion (4,)), in one message per mesh."""
        for name, (position, quaternion) in transforms.items():
            with self.meshes[name].hold_sync():
                self.meshes[name].position = tuple(float(v) for v in position)
                self.meshes[name].quaternion = tuple(float(v) for v in quaternion)

    def set_weights(self, weights):
        for name, values in weights.items():
            self.meshes[name].morphTargetInfluences = [float(v) for v in values]

    def scale_target(self, index: int, factors) -> list:
        """Morph target ``index`` of each named mesh becomes ``base + factor * (target
        as built - base)``: one array message per mesh whose factor changed, none for
        the others; the tracks, the clip and the action are left as they are.

        factors : mapping name -> float. Returns the names that were sent.
        """
        sent = []
        for name, factor in factors.items():
            factor = float(factor)
            if not np.isfinite(factor):
                raise ValueError(f"morph target {index} of {name!r}: factor must be finite, got {factor}")
            if self.target_scales[name][index] == factor:
                continue
            base, deltas = self._targets[name]
            target = self.meshes[name].geometry.morphAttributes["position"][index]
            target.array = (base + np.float32(factor) * deltas[index]).astype(np.float32)
            self.target_scales[name][index] = factor
            sent.append(name)
        return sent

    def animate(self, tracks, duration: float):
        """Play ``workbench.ui.tracks`` dicts (made into new track widgets)."""
        return self.animate_tracks([make_track(t) for t in tracks], duration)

    def animate_tracks(self, track_widgets, duration: float):
        """Play already-made track widgets: those reused from an earlier clip are
        not sent again, only the new ones."""
        clip = three.AnimationClip(name="character", tracks=list(track_widgets),
                                   duration=float(max(duration, 1e-3)))
        action = self.stage.play_clip(clip)
        self.action_box.children = (action,)
        self.duration = float(max(duration, 1e-3))
        if self.playhead is not None:
            self.playhead.sync(self)
        return action

    def sync_to(self, playing: bool, seconds: float) -> None:
        """Called by the playhead: the action at ``seconds``, running or held."""
        if self.stage.action is not None:
            sync_action(self.stage.action, playing, min(max(seconds, 0.0), self.duration))
