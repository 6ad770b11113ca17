"""The procedural object families. Each turns seeded draws into a `Design`.

Every family's docstring lists its parameters (the names `ObjectSpec.params` may override); the
schema next to it gives each one's allowed values. Shared parameters, in most families:
width, height, depth, front_style (inset | overlay), gap, front_thickness, panel_thickness,
handle, handle_shape, handle_thickness, handle_standoff, handle_length, handle_edge_offset,
door_upper, door_damping, door_friction, drawer_open_frac, drawer_damping, drawer_friction,
surface_mu (not sampled: 1.0 unless overridden).
Hinge sides: left = -y_O, right = +y_O (as seen standing in front of the object), top, bottom.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .appliances import (
    DISHWASHER,
    FRIDGE,
    MICROWAVE,
    OVEN,
    SAFE,
    WASHER,
    dishwasher,
    microwave,
    oven,
    refrigerator,
    safe,
    washing_machine,
)
from .furniture import CABINET, CHEST, TABLE, WARDROBE, drawer_chest, storage_cabinet, table_with_drawers, wardrobe
from .params import Draw, ParamDef
from .parts import Design


@dataclass(frozen=True)
class Family:
    """A named generator: `generate(draw) -> Design` with its parameter `schema`."""

    name: str
    generate: Callable[[Draw], Design]
    schema: dict[str, ParamDef]

    @property
    def doc(self) -> str:
        return self.generate.__doc__ or ""



FAMILIES: dict[str, Family] = {
    f.name: f for f in (
        Family("storage_cabinet", storage_cabinet, CABINET),
        Family("drawer_chest", drawer_chest, CHEST),
        Family("wardrobe", wardrobe, WARDROBE),
        Family("refrigerator", refrigerator, FRIDGE),
        Family("microwave", microwave, MICROWAVE),
        Family("safe", safe, SAFE),
        Family("oven", oven, OVEN),
        Family("dishwasher", dishwasher, DISHWASHER),
        Family("table_with_drawers", table_with_drawers, TABLE),
        Family("washing_machine", washing_machine, WASHER),
    )
}
