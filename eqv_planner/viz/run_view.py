"""What `eqv-planner run --meshcat / --html` shows: per step, the observed cloud coloured by
predicted affordance, the top proposals coloured by critic score, the planner's rejections, the
chosen action with its approach path, and the executed motion, played back end to end.

Scene tree (each folder can be shown or hidden; a folder coloured by a scale names it):
  /drake/scene/<model>/...              the object, animated
  /drake/scene/eqv_gripper/...          the gripper, moving through each step's motion
  /eqv/step_NN/observation/cloud (affordance 0 purple to 1 yellow)   observed points
  /eqv/step_NN/observation/camera (x red, y green, z blue)   the camera pose X_WC
  /eqv/step_NN/proposals (critic score 0 red to 1 green)/top/KKK_score_S   best-ranked, not tried
  /eqv/step_NN/proposals (critic score 0 red to 1 green)/rejected/KKK_score_S_<reason>
  /eqv/step_NN/chosen/{gripper, point, frame G (x red, y green, z blue), path}   the executed
                                        action: the gripper and the point at contact, G's axes,
                                        the waypoints from the start pose to the stroke's end

The exported page also lays the scales over its bottom-left corner (legend.overlay_html). The
opening camera frames the object (camera.framing_view).
"""

from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from eqv_planner.sim.primitives import PrimitiveConfig, primitive_waypoints

from .camera import CameraView, corners_W, framing_view, geometry_corners_B
from .draw import CHOSEN, colormap, draw_cloud, draw_gripper_marker, draw_path, draw_point, draw_triad, rgba
from .legend import AFFORDANCE, SCORE, overlay_html
from .meshcat_io import write_html
from .recording import Recorder, scene_visualizer

ROOT = "/eqv"
OBSERVATION_HOLD = 0.5  # [s] of playback showing the observed state before a step's motion
# [m] The points lie on the object's surfaces, which hide about half of each: a few pixels across
# at the opening camera's distance, so the affordance map reads as a coloured layer.
CLOUD_POINT_SIZE = 0.012
AXES = "(x red, y green, z blue)"


def step_path(step: int) -> str:
    return f"{ROOT}/step_{step:02d}"


def cloud_path(step: int, *, coloured: bool) -> str:
    """The step's observed cloud; its name states the scale when it is coloured by affordance."""
    return f"{step_path(step)}/observation/cloud" + (f" ({AFFORDANCE.label})" if coloured else "")


def proposals_path(step: int) -> str:
    return f"{step_path(step)}/proposals ({SCORE.label})"


def action_waypoints_W(*, action, config: PrimitiveConfig) -> np.ndarray:
    """(K, 3) fingertip-centre waypoints of the primitive in W (start, contact, ..., end)."""
    q = primitive_waypoints(primitive=action.primitive, config=config).q
    X_WF = RigidTransform(RotationMatrix(action.R_WG), np.asarray(action.p_W, dtype=float))
    return np.array([X_WF @ qi[:3] for qi in q])


def _safe(text: str) -> str:
    return "".join(c if (c.isalnum() or c in "._-") else "_" for c in text)


@dataclass
class RunViz:
    """Collects the views of one scenario run into a Meshcat (live and/or exported to HTML)."""

    meshcat: object
    html: Path | None = None
    top_n: int = 20  # proposals drawn per step (best first)
    primitive_config: PrimitiveConfig = field(default_factory=PrimitiveConfig)
    recorder: Recorder | None = None
    steps: list = field(default_factory=list)  # step index -> start time on the run's clock
    scales: list = field(default_factory=list)  # the colour scales drawn, for the exported legend
    camera: CameraView | None = None  # the opening view, set once the object's pose is known

    def scene_hook(self):
        """The `visualizer=` a Scene takes to show its geometry in this view's Meshcat."""
        return scene_visualizer(self.meshcat)

    def attach(self, *, scene) -> None:
        """Call once the Scene (built with visualizer=self.scene_hook()) exists."""
        if getattr(scene.visualizer, "meshcat", None) is not self.meshcat:
            raise ValueError("RunViz.attach: the scene must be built with Scene(..., visualizer=viz.scene_hook())")
        self.scene = scene
        self.recorder = Recorder(scene=scene)
        self._corners_B = geometry_corners_B(plant=scene.plant, scene_graph=scene.scene_graph,
                                             instances=[scene.object_instance])
        scene.diagram.ForcedPublish(scene.context)  # loads the geometry

    def _frame_object(self, poses: dict[str, np.ndarray]) -> None:
        """Opens the view on the object at body poses `poses` (Meshcat path -> X_WB), once: a
        live viewer's camera is not moved again after it has been placed."""
        if self.camera is not None:
            return
        X_WB = {i: poses[self.recorder.paths[i]] for i in self._corners_B}
        X_WO = self.scene.frame_O.GetPoseInParentFrame(self.scene.plant_context)
        self.camera = framing_view(X_WO=X_WO, p_W=corners_W(corners_B=self._corners_B, X_WB=X_WB))
        self.camera.apply(self.meshcat)

    def _scale(self, scale) -> None:
        if scale not in self.scales:
            self.scales.append(scale)

    # ----- per step ----------------------------------------------------------------------------
    def begin_step(self, *, step: int) -> None:
        """Marks the start of a step on the playback clock (its folder is shown from here)."""
        self.steps.append((step, self.recorder.duration))

    def show_observation(self, *, step: int, observation, affordance: np.ndarray | None = None) -> None:
        """affordance (N,) in [0, 1] colours the cloud (None: grey)."""
        self._frame_object(self.recorder.poses())  # the scene holds the observed state
        rgb = None if affordance is None else colormap(affordance, name=AFFORDANCE.cmap)
        draw_cloud(self.meshcat, cloud_path(step, coloured=rgb is not None), p_W=observation.p_W, rgb=rgb,
                   point_size=CLOUD_POINT_SIZE)
        draw_triad(self.meshcat, f"{step_path(step)}/observation/camera {AXES}",
                   X_WT=RigidTransform(np.asarray(observation.X_WC)), length=0.08)
        if rgb is not None:
            self._scale(AFFORDANCE)

    def show_decision(self, *, step: int, ranked: list, plan) -> None:
        """ranked: policy.RankedAction best first; plan: planner.PlanResult."""
        base = proposals_path(step)
        rejected = {id(r.action): r for r in plan.rejected}
        shown = 0
        for k, item in enumerate(ranked):
            if plan.action is not None and item.action is plan.action:
                continue
            rej = rejected.get(id(item.action))
            if rej is None and shown >= self.top_n:
                continue
            color = rgba(colormap([item.score], name=SCORE.cmap)[0])
            X_WG = RigidTransform(RotationMatrix(item.action.R_WG), item.action.p_W)
            if rej is None:
                name = f"{base}/top/{k:03d}_score_{item.score:.2f}"
                shown += 1
            else:
                name = f"{base}/rejected/{k:03d}_score_{item.score:.2f}_{_safe(rej.reason)}"
            draw_gripper_marker(self.meshcat, name, X_WG=X_WG, color=color)
            self._scale(SCORE)
        if plan.action is not None:
            self.show_action(step=step, action=plan.action)

    def show_action(self, *, step: int, action) -> None:
        """The executed action: gripper marker and point at contact, G's axes, the waypoints from
        the start pose through contact to the stroke's end."""
        base = f"{step_path(step)}/chosen"
        p_W = np.asarray(action.p_W, dtype=float)
        X_WG = RigidTransform(RotationMatrix(action.R_WG), p_W)
        draw_gripper_marker(self.meshcat, f"{base}/gripper", X_WG=X_WG, color=CHOSEN, size=0.05, line_width=6.0)
        draw_point(self.meshcat, f"{base}/point", p_W=p_W, color=CHOSEN, radius=0.01)
        draw_triad(self.meshcat, f"{base}/frame G {AXES}", X_WT=X_WG, length=0.05)
        draw_path(self.meshcat, f"{base}/path", points_W=action_waypoints_W(action=action,
                                                                            config=self.primitive_config),
                  color=CHOSEN)

    @contextmanager
    def recording(self, *, step: int):
        """Around `execute(..., recorder=viz.recorder)`: the motion of this step."""
        n = len(self.recorder.frames)
        self.recorder.begin(hold=OBSERVATION_HOLD)
        try:
            yield self.recorder
        finally:
            self.recorder.end()
            if len(self.recorder.frames) == n:  # rejected before simulating: show the start pose
                self.recorder.sample_now(hold=OBSERVATION_HOLD)
            self._frame_object(self.recorder.frames[n][1])  # the step's first frame: its reset state

    # ----- end of run --------------------------------------------------------------------------
    def finish(self) -> Path | None:
        """Sets the playback (each step's folder shown during its step) and writes the HTML."""
        self.recorder.sample_now(hold=OBSERVATION_HOLD)  # the final state
        self._frame_object(self.recorder.frames[0][1])
        end = self.recorder.duration
        visibility = {}
        for i, (step, t0) in enumerate(self.steps):
            t1 = self.steps[i + 1][1] - 1e-3 if i + 1 < len(self.steps) else end
            visibility[step_path(step)] = [(t0, t1)]
        self.meshcat.SetAnimation(self.recorder.animation(visibility=visibility))
        if self.html is not None:
            return write_html(meshcat=self.meshcat, path=self.html, overlay=overlay_html(scales=tuple(self.scales)))
        return None
