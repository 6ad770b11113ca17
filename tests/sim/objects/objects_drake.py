"""Drake scaffolding for the object tests: load a generated model, set joints, query contact."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from eqv_planner.sim.objects import ObjectModel

SEEDS = range(25)


def load_plant(model: ObjectModel, *, X_WO: RigidTransform | None = None,
               time_step: float = 0.005) -> tuple[MultibodyPlant, object]:
    """A finalized bare plant with the base link welded to the world at X_WO."""
    plant = MultibodyPlant(time_step)
    (instance,) = Parser(plant).AddModelsFromString(model.sdf, "sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(model.base_link, instance),
                     X_WO or RigidTransform())
    plant.Finalize()
    return plant, instance


@dataclass
class Scene:
    diagram: object
    plant: MultibodyPlant
    scene_graph: object
    instance: object
    context: object  # the diagram's

    @property
    def plant_context(self):
        return self.plant.GetMyMutableContextFromRoot(self.context)

    def set_q(self, q: dict[str, float]) -> None:
        pc = self.plant_context
        positions = self.plant.GetPositions(pc)
        for name, value in q.items():
            positions[self.plant.GetJointByName(name, self.instance).position_start()] = value
        self.plant.SetPositions(pc, positions)

    def _query(self):
        return self.scene_graph.get_query_output_port().Eval(
            self.scene_graph.GetMyContextFromRoot(self.context))

    def _bodies(self, inspector, id_a, id_b):
        ba = self.plant.GetBodyFromFrameId(inspector.GetFrameId(id_a))
        bb = self.plant.GetBodyFromFrameId(inspector.GetFrameId(id_b))
        return ba, bb

    def penetrations(self, *, tol: float) -> list[tuple[str, str, float]]:
        """Pairs of geometries on different bodies penetrating deeper than tol."""
        query = self._query()
        inspector = query.inspector()
        out = []
        for pen in query.ComputePointPairPenetration():
            ba, bb = self._bodies(inspector, pen.id_A, pen.id_B)
            if ba.index() != bb.index() and pen.depth > tol:
                out.append((f"{ba.name()}/{inspector.GetName(pen.id_A)}",
                            f"{bb.name()}/{inspector.GetName(pen.id_B)}", pen.depth))
        return out

    def min_distance(self, *, within: float) -> float:
        """Smallest signed distance between geometries of different bodies (inf if > within)."""
        query = self._query()
        inspector = query.inspector()
        best = np.inf
        for r in query.ComputeSignedDistancePairwiseClosestPoints(within):
            ba, bb = self._bodies(inspector, r.id_A, r.id_B)
            if ba.index() != bb.index():
                best = min(best, r.distance)
        return best


def load_scene(model: ObjectModel, *, sdf: str | None = None, extra_sdf: str | None = None,
               X_WO: RigidTransform | None = None) -> Scene:
    """Plant + SceneGraph in a diagram. Drake's default filter of parent-child contact is off,
    so that every pair of links is checked unless the model's own filter group removes it."""
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlantSceneGraph(builder, 0.005)
    plant.set_adjacent_bodies_collision_filters(False)
    (instance,) = Parser(plant).AddModelsFromString(sdf or model.sdf, "sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(model.base_link, instance),
                     X_WO or RigidTransform())
    if extra_sdf:
        Parser(plant).AddModelsFromString(extra_sdf, "sdf")
    plant.Finalize()
    diagram = builder.Build()
    return Scene(diagram, plant, sg, instance, diagram.CreateDefaultContext())


def joint_configurations(model: ObjectModel, *, seed: int, n_random: int = 6):
    """(label, q) pairs: all closed, each joint at each limit with the others closed, all joints
    at their upper limits, and random configurations."""
    parts = model.movable_parts
    closed = {p.joint_name: 0.0 for p in parts}
    yield "closed", closed
    for p in parts:
        yield f"{p.joint_name}=lower", {**closed, p.joint_name: p.lower}
        yield f"{p.joint_name}=upper", {**closed, p.joint_name: p.upper}
    yield "all upper", {p.joint_name: p.upper for p in parts}
    rng = np.random.default_rng(seed)
    for i in range(n_random):
        yield f"random{i}", {p.joint_name: float(rng.uniform(p.lower, p.upper)) for p in parts}
