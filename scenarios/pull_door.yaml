# Pull a closed microwave door open by its vertical bar handle (side hinge).
_object: &object
  family: microwave
  seed: 0
  params: {handle: bar_v}
_common: &common
  object: *object
  initial_state: {mode: closed}
  action: {primitive: pulling, part: door_1, at: handle}
z:
  <<: *common
  pose: {translation: [0.6, 0.3, 0.0], rotation: !Rpy {deg: [0, 0, 60]}}
so3:
  <<: *common
  pose: {translation: [0.2, -0.8, 1.0], rotation: !Uniform {}}
  seed: 5
