"""Playback of executed steps: body poses sampled during `rollout.execute`, one animation for a run.

MeshcatVisualizer's own recording keys frames by Context time, and every trial restarts at time 0,
so successive steps would overwrite each other. The Recorder samples the poses itself, on the
simulator's monitor, and lays the steps end to end on one clock.
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import MeshcatAnimation, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.math import RigidTransform
from pydrake.multibody.tree import BodyIndex

SCENE_PREFIX = "scene"  # MeshcatVisualizer prefix: geometry under /drake/scene/<model>/<body>
FPS = 30.0


def add_scene_visualizer(*, builder, scene_graph, meshcat) -> MeshcatVisualizer:
    """Illustration geometry of the whole scene, loaded once; poses come from the Recorder.

    No periodic publishing during simulation (a trial runs ~20x faster than real time, a live
    view could not follow it) and no delete on every trial's Initialize (it would resend meshes).
    """
    params = MeshcatVisualizerParams(role=Role.kIllustration, prefix=SCENE_PREFIX,
                                     delete_on_initialization_event=False, publish_period=np.inf)
    return MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)


@dataclass(frozen=True)
class SceneView:
    """What `scene_visualizer` added to a Scene: the Meshcat it draws in and Drake's visualizer."""

    meshcat: object
    visualizer: MeshcatVisualizer


def scene_visualizer(meshcat):
    """The hook a Scene takes as `visualizer=`: shows its illustration geometry in `meshcat`."""

    def attach(*, builder, scene_graph) -> SceneView:
        return SceneView(meshcat=meshcat, visualizer=add_scene_visualizer(builder=builder, scene_graph=scene_graph,
                                                                          meshcat=meshcat))
    return attach


def body_paths(scene) -> dict[int, str]:
    """Body index -> the Meshcat path MeshcatVisualizer gives its frame (bodies with geometry)."""
    plant, inspector = scene.plant, scene.scene_graph.model_inspector()
    paths = {}
    for i in range(plant.num_bodies()):
        frame_id = plant.GetBodyFrameIdIfExists(BodyIndex(i))
        if frame_id is None or not inspector.NumGeometriesForFrameWithRole(frame_id, Role.kIllustration):
            continue
        name = inspector.GetName(frame_id).replace("::", "/")
        paths[i] = f"/drake/{SCENE_PREFIX}/{name}"
    return paths


@dataclass
class Recorder:
    """Samples the scene's body poses at FPS while a trial runs; `animation()` plays them all.

    Use `sample_now()` for a still frame (e.g. the observed state) and `begin()` / `end()`
    around a trial; `rollout.execute(..., recorder=r)` calls `on_step` from its monitor.
    """

    scene: object
    fps: float = FPS
    frames: list = field(default_factory=list)  # (t_run, {path: X_WB 4x4})
    _t0: float = 0.0  # run clock at the start of the current trial
    _next: float = 0.0  # trial time of the next sample
    _active: bool = False  # between begin() and end()
    _hold: float = 0.0

    def __post_init__(self) -> None:
        self.paths = body_paths(self.scene)

    @property
    def duration(self) -> float:
        return self.frames[-1][0] if self.frames else 0.0

    def poses(self) -> dict[str, np.ndarray]:
        """The current body poses: Meshcat path -> X_WB (4x4)."""
        plant, ctx = self.scene.plant, self.scene.plant_context
        return {path: plant.EvalBodyPoseInWorld(ctx, plant.get_body(BodyIndex(i))).GetAsMatrix4()
                for i, path in self.paths.items()}

    def sample_now(self, hold: float = 0.0) -> None:
        """A still frame of the current state (held `hold` seconds on the run's clock)."""
        t = self.duration + (1.0 / self.fps if self.frames else 0.0)
        poses = self.poses()
        self.frames.append((t, poses))
        if hold > 0:
            self.frames.append((t + hold, poses))

    def begin(self, *, hold: float = 0.0) -> None:
        """A trial starts; its first frame (the reset state) is held `hold` seconds."""
        self._t0 = self.duration + (1.0 / self.fps if self.frames else 0.0)
        self._next, self._hold, self._active = 0.0, hold, True

    def on_step(self, t_trial: float) -> None:
        if not self._active or t_trial + 1e-9 < self._next:
            return
        poses = self.poses()
        self.frames.append((self._t0 + t_trial, poses))
        if self._hold > 0:
            self._t0 += self._hold
            self.frames.append((self._t0 + t_trial, poses))
            self._hold = 0.0
        self._next = t_trial + 1.0 / self.fps

    def end(self) -> None:
        self._active = False

    def animation(self, *, visibility: dict[str, list[tuple[float, float]]] | None = None) -> MeshcatAnimation:
        """The recorded frames as one animation; visibility: path -> [(t0, t1)] shown intervals."""
        anim = MeshcatAnimation(frames_per_second=self.fps)
        anim.set_autoplay(True)
        for t, poses in self.frames:
            frame = int(round(t * self.fps))
            for path, X in poses.items():
                anim.SetTransform(frame, path, RigidTransform(X))
        if visibility and self.frames:
            last = int(round(self.duration * self.fps))
            for path, intervals in visibility.items():
                prev = None  # a key at frame 0, then one at each change
                for frame in range(last + 1):
                    # The last frame is rounded, up to half a frame past the recording's end,
                    # where the last interval ends: it must still show what the end shows.
                    t = min(frame / self.fps, self.duration)
                    shown = any(a - 1e-9 <= t <= b + 1e-9 for a, b in intervals)
                    if shown != prev:
                        anim.SetProperty(frame, path, "visible", shown)
                    prev = shown
        return anim
