# Pull a closed drawer open by its bar handle (Where2Act's pulling primitive).
# `z`: the chest stands upright, turned about world z. `so3`: rotated uniformly at random in
# SO(3) (gravity is off, so the physics does not care which way is up).
_object: &object
  family: drawer_chest
  seed: 0
  params: {rows: 1, cols: 1, handle: bar_h}
_action: &action
  primitive: pulling
  part: drawer_1
  at: handle
z:
  object: *object
  pose:
    translation: [0.8, 0.2, 0.0]
    rotation: !Rpy {deg: [0, 0, 25]}
  initial_state: {mode: closed}
  action: *action
so3:
  object: *object
  pose:
    translation: [0.5, -0.4, 1.2]
    rotation: !Uniform {}
  seed: 3
  initial_state: {mode: closed}
  action: *action
