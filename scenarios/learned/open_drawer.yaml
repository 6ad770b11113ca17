# Learned closed loop: open a drawer by 15 cm (pulling), on a train category (drawer chest) and
# a held-out one (table with drawers), upright (z) and rotated arbitrarily (so3).
_task: &task {mode: goal, goal: open_drawer, max_steps: 6}
train_z:
  object: {family: drawer_chest, seed: 0, params: {rows: 1, cols: 1, handle: bar_h}}
  pose: {translation: [0.2, -0.3, 0.0], rotation: !Rpy {deg: [0, 0, 30]}}
  initial_state: {mode: closed}
  task: *task
  seed: 0
train_so3:
  object: {family: drawer_chest, seed: 0, params: {rows: 1, cols: 1, handle: bar_h}}
  pose: {translation: [0.5, -0.4, 1.2], rotation: !Uniform {}}
  initial_state: {mode: closed}
  task: *task
  seed: 3
test_z:
  object: {family: table_with_drawers, seed: 2}
  pose: {translation: [0.0, 0.5, 0.0], rotation: !Rpy {deg: [0, 0, -30]}}
  initial_state: {mode: closed}
  task: *task
  seed: 2
test_so3:
  object: {family: table_with_drawers, seed: 2}
  pose: {translation: [0.0, 0.5, 0.6], rotation: !Uniform {}}
  initial_state: {mode: closed}
  task: *task
  seed: 4
