# Learned closed loop: push an open drawer to within 2 cm of closed, train category (drawer
# chest) and held-out (table with drawers), z and so3.
_task: &task {mode: goal, goal: close_drawer, max_steps: 4}
train_z:
  object: {family: drawer_chest, seed: 0, params: {rows: 1, cols: 1, handle: bar_h}}
  pose: {translation: [0.8, 0.0, 0.0], rotation: !Rpy {deg: [0, 0, -40]}}
  initial_state: {mode: closed, q: {drawer_1_joint: 0.15}}
  task: *task
  seed: 1
train_so3:
  object: {family: drawer_chest, seed: 0, params: {rows: 1, cols: 1, handle: bar_h}}
  pose: {translation: [-0.3, 0.6, 0.9], rotation: !Uniform {}}
  initial_state: {mode: closed, q: {drawer_1_joint: 0.15}}
  task: *task
  seed: 11
test_z:
  object: {family: table_with_drawers, seed: 2}
  pose: {translation: [0.0, 0.5, 0.0], rotation: !Rpy {deg: [0, 0, -30]}}
  initial_state: {mode: closed, q: {drawer_1_joint: 0.2}}
  task: *task
  seed: 2
test_so3:
  object: {family: table_with_drawers, seed: 2}
  pose: {translation: [0.0, 0.5, 0.6], rotation: !Uniform {}}
  initial_state: {mode: closed, q: {drawer_1_joint: 0.2}}
  task: *task
  seed: 5
