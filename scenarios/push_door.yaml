# Push a half-open microwave door closed. With a `part` action the approach direction is in the
# part's own (closed) frame, so "into the front" follows the swung-open door.
_object: &object
  family: microwave
  seed: 0
  params: {handle: bar_v}
_common: &common
  object: *object
  initial_state: {q: {door_1_joint: 0.9}}
  action: {primitive: pushing, part: door_1, at: center}
z:
  <<: *common
  pose: {translation: [0.6, 0.3, 0.0], rotation: !Rpy {deg: [0, 0, -75]}}
so3:
  <<: *common
  pose: {translation: [1.0, 0.1, -0.5], rotation: !Uniform {}}
  seed: 8
