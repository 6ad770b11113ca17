"""What `eqv-planner run --meshcat / --html` shows: per step, the observed cloud coloured by
predicted affordance, the top proposals coloured by score, the planner's rejections, the chosen
action with its approach path, and the executed motion, played back end to end.

Scene tree (each folder can be shown or hidden):
  /drake/scene/...                      object and gripper (MeshcatVisualizer), animated
  /eqv/legend/<scale>                   colour bars naming the scales
  /eqv/step_NN/observation/cloud        observed points, coloured by affordance
  /eqv/step_NN/observation/camera       the camera pose X_WC (triad)
  /eqv/step_NN/proposals/top/KKK_...    best-ranked proposals not tried by the planner
  /eqv/step_NN/proposals/rejected/KKK_... proposals the planner rejected (reason in the name)
  /eqv/step_NN/chosen/{gripper,triad,path}  the executed action and its waypoints
"""

from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from eqv_planner.sim.primitives import PrimitiveConfig, primitive_waypoints

from .draw import (
    AFFORDANCE_CMAP,
    CHOSEN,
    SCORE_CMAP,
    colormap,
    draw_cloud,
    draw_colorbar,
    draw_gripper_marker,
    draw_path,
    draw_triad,
    rgba,
)
from .meshcat_io import write_html
from .recording import Recorder, scene_visualizer

ROOT = "/eqv"
OBSERVATION_HOLD = 0.5  # [s] of playback showing the observed state before a step's motion


def step_path(step: int) -> str:
    return f"{ROOT}/step_{step:02d}"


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
    _legend_drawn: set = field(default_factory=set)
    _view: tuple | None = None  # (camera p_W, target p_W) for the initial viewpoint

    def scene_hook(self):
        """The `visualizer=` a Scene takes to show its geometry in this view's Meshcat."""
        return scene_visualizer(self.meshcat)

    def attach(self, *, scene) -> None:
        """Call once the Scene (built with visualizer=self.scene_hook()) exists."""
        if getattr(scene.visualizer, "meshcat", None) is not self.meshcat:
            raise ValueError("RunViz.attach: the scene must be built with Scene(..., visualizer=viz.scene_hook())")
        self.scene = scene
        self.recorder = Recorder(scene=scene)
        scene.diagram.ForcedPublish(scene.context)  # loads the geometry

    # ----- legends -----------------------------------------------------------------------------
    def _legend(self, *, name: str, cmap: str, anchor_W: np.ndarray, offset: float) -> None:
        if name in self._legend_drawn:
            return
        self._legend_drawn.add(name)
        draw_colorbar(self.meshcat, f"{ROOT}/legend", name=name, cmap=cmap, p_W=anchor_W + [0.0, offset, 0.0])

    def _anchor(self, p_W: np.ndarray) -> np.ndarray:
        """Beside the observed cloud: past its +y extent, at its lowest height."""
        return np.array([p_W[:, 0].mean(), p_W[:, 1].max() + 0.1, p_W[:, 2].min()])

    # ----- per step ----------------------------------------------------------------------------
    def begin_step(self, *, step: int) -> None:
        """Marks the start of a step on the playback clock (its folder is shown from here)."""
        self.steps.append((step, self.recorder.duration))

    def show_observation(self, *, step: int, observation, affordance: np.ndarray | None = None) -> None:
        """affordance (N,) in [0, 1] colours the cloud (None: grey)."""
        base = f"{step_path(step)}/observation"
        p_W = observation.p_W
        rgb = None if affordance is None else colormap(affordance, name=AFFORDANCE_CMAP)
        draw_cloud(self.meshcat, f"{base}/cloud", p_W=p_W, rgb=rgb)
        X_WC = np.asarray(observation.X_WC)
        draw_triad(self.meshcat, f"{base}/camera", X_WT=RigidTransform(X_WC), length=0.08)
        if self._view is None:  # open the viewer where the robot's camera looked from
            self._view = (X_WC[:3, 3], p_W.mean(axis=0))
        if affordance is not None:
            self._legend(name="affordance", cmap=AFFORDANCE_CMAP, anchor_W=self._anchor(p_W), offset=0.0)

    def show_decision(self, *, step: int, ranked: list, plan) -> None:
        """ranked: policy.RankedAction best first; plan: planner.PlanResult."""
        base = f"{step_path(step)}/proposals"
        rejected = {id(r.action): r for r in plan.rejected}
        shown = 0
        for k, item in enumerate(ranked):
            if plan.action is not None and item.action is plan.action:
                continue
            rej = rejected.get(id(item.action))
            if rej is None and shown >= self.top_n:
                continue
            color = rgba(colormap([item.score], name=SCORE_CMAP)[0])
            X_WG = RigidTransform(RotationMatrix(item.action.R_WG), item.action.p_W)
            if rej is None:
                name = f"{base}/top/{k:03d}_score_{item.score:.2f}"
                shown += 1
            else:
                name = f"{base}/rejected/{k:03d}_score_{item.score:.2f}_{_safe(rej.reason)}"
            draw_gripper_marker(self.meshcat, name, X_WG=X_WG, color=color)
        if ranked:
            anchor = self._anchor(np.array([r.action.p_W for r in ranked]))
            self._legend(name="proposal score", cmap=SCORE_CMAP, anchor_W=anchor, offset=0.06)
        if plan.action is not None:
            self.show_action(step=step, action=plan.action, score=plan.score)

    def show_action(self, *, step: int, action, score: float | None = None) -> None:
        """The executed action: gripper marker at contact, triad of G, waypoints from the start pose."""
        base = f"{step_path(step)}/chosen"
        X_WG = RigidTransform(RotationMatrix(action.R_WG), np.asarray(action.p_W, dtype=float))
        draw_gripper_marker(self.meshcat, f"{base}/gripper", X_WG=X_WG, color=CHOSEN, size=0.05, line_width=6.0)
        draw_triad(self.meshcat, f"{base}/triad", X_WT=X_WG, length=0.05)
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

    def _object_view(self) -> tuple[np.ndarray, np.ndarray]:
        """A front-left-above view of the object at its first recorded pose."""
        model = self.scene.object_model
        path = next(p for i, p in self.recorder.paths.items() if p.endswith(f"/{model.base_link}"))
        X_WB = self.recorder.frames[0][1][path] if self.recorder.frames else np.eye(4)
        target = X_WB[:3, 3]
        extent = float(np.linalg.norm(model.size_O))
        return target + extent * np.array([1.6, 0.9, 1.0]), target

    # ----- end of run --------------------------------------------------------------------------
    def finish(self) -> Path | None:
        """Sets the playback (each step's folder shown during its step) and writes the HTML."""
        self.recorder.sample_now(hold=OBSERVATION_HOLD)  # the final state
        end = self.recorder.duration
        visibility = {}
        for i, (step, t0) in enumerate(self.steps):
            t1 = self.steps[i + 1][1] - 1e-3 if i + 1 < len(self.steps) else end
            visibility[step_path(step)] = [(t0, t1)]
        self.meshcat.SetAnimation(self.recorder.animation(visibility=visibility))
        self.meshcat.SetCameraPose(*(self._view or self._object_view()))
        if self.html is not None:
            return write_html(meshcat=self.meshcat, path=self.html)
        return None
