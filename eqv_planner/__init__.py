"""eqv_planner: SE(3)-equivariant affordance learning and primitive planning on Drake."""

__version__ = "0.1.0"
