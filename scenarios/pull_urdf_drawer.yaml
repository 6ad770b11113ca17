# Bring your own object: pull the drawer of a URDF cabinet (models/examples/drawer_cabinet.urdf).
# The file welds its carcass to the world; the stack replaces that weld with the scenario pose.
_common: &common
  object: {file: ../models/examples/drawer_cabinet.urdf}
  initial_state: {mode: closed}
  action: {primitive: pulling, part: drawer, at: handle}
z:
  <<: *common
  pose: {translation: [0.5, 0.5, 0.0], rotation: !Rpy {deg: [0, 0, 140]}}
so3:
  <<: *common
  pose: {translation: [-0.2, 0.3, 0.8], rotation: !Uniform {}}
  seed: 2
