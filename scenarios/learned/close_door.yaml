# Learned closed loop: push an open door to within 5° of closed, train category (microwave) and
# held-out (washing machine), z and so3; and train_so3 with the part-kind prior.
_task: &task {mode: goal, goal: close_door, max_steps: 4}
train_z:
  object: {family: microwave, seed: 0, params: {handle: bar_v}}
  pose: {translation: [0.6, 0.3, 0.0], rotation: !Rpy {deg: [0, 0, 60]}}
  initial_state: {mode: closed, q: {door_1_joint: 0.9}}
  task: *task
  seed: 1
train_so3:
  object: {family: microwave, seed: 0, params: {handle: bar_v}}
  pose: {translation: [0.6, 0.3, 0.5], rotation: !Uniform {}}
  initial_state: {mode: closed, q: {door_1_joint: 0.9}}
  task: *task
  seed: 2
test_z:
  object: {family: washing_machine, seed: 0}
  pose: {translation: [0.0, -0.4, 0.0], rotation: !Rpy {deg: [0, 0, 15]}}
  initial_state: {mode: closed, q: {door_2_joint: 0.8}}
  task: *task
  seed: 3
test_so3:
  object: {family: washing_machine, seed: 0}
  pose: {translation: [0.0, -0.4, 0.5], rotation: !Uniform {}}
  initial_state: {mode: closed, q: {door_2_joint: 0.8}}
  task: *task
  seed: 4
# The same with the part-kind prior (task.kind_prior: the map x P(door)^power where the shipped
# checkpoint's part-kind head finds min_points or more door points; models/README.md).
train_so3_kind_prior:
  object: {family: microwave, seed: 0, params: {handle: bar_v}}
  pose: {translation: [0.6, 0.3, 0.5], rotation: !Uniform {}}
  initial_state: {mode: closed, q: {door_1_joint: 0.9}}
  task: {mode: goal, goal: close_door, max_steps: 4, kind_prior: {power: 0.125, min_points: 50}}
  seed: 2
