"""Adding an ObjectModel to a MultibodyPlant: the one place that knows how objects are loaded."""

from pydrake.geometry import SceneGraph
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex

from .types import ObjectModel


def add_object_to_plant(
    *, plant: MultibodyPlant, scene_graph: SceneGraph, model: ObjectModel, frame_O: Frame
) -> ModelInstanceIndex:
    """Parse `model` into `plant` (before Finalize) and weld its base link to `frame_O`.

    After this call every object joint's default position is its closed value (lower limit).
    """
    (instance,) = Parser(plant).AddModelsFromString(model.sdf, "sdf")
    plant.WeldFrames(frame_O, plant.GetFrameByName(model.base_link, instance))
    return instance
