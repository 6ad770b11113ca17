# Push an open drawer closed (pushing into the front of the drawer).
_object: &object
  family: drawer_chest
  seed: 0
  params: {rows: 1, cols: 1, handle: bar_h}
_common: &common
  object: *object
  initial_state: {q: {drawer_1_joint: 0.15}}
  action: {primitive: pushing, part: drawer_1, at: center}
z:
  <<: *common
  pose: {translation: [0.8, 0.0, 0.0], rotation: !Rpy {deg: [0, 0, -40]}}
so3:
  <<: *common
  pose: {translation: [-0.3, 0.6, 0.9], rotation: !Uniform {}}
  seed: 11
