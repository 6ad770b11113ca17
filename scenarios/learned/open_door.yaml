# Learned closed loop: open a door by 30° (pulling), on a train category (storage cabinet) and a
# held-out one (safe), upright (z) and rotated arbitrarily (so3); and train_so3 with the part-kind
# and handle priors.
_task: &task {mode: goal, goal: open_door, max_steps: 6}
train_z:
  object: {family: storage_cabinet, seed: 3}
  pose: {translation: [0.2, -0.3, 0.0], rotation: !Rpy {deg: [0, 0, 10]}}
  initial_state: {mode: closed}
  task: *task
  seed: 6
train_so3:
  object: {family: storage_cabinet, seed: 3}
  pose: {translation: [0.2, -0.3, 0.4], rotation: !Uniform {}}
  initial_state: {mode: closed}
  task: *task
  seed: 7
test_z:
  object: {family: safe, seed: 1}
  pose: {translation: [0.0, 0.4, 0.0], rotation: !Rpy {deg: [0, 0, -20]}}
  initial_state: {mode: closed}
  task: *task
  seed: 1
test_so3:
  object: {family: safe, seed: 1}
  pose: {translation: [0.0, 0.4, 0.7], rotation: !Uniform {}}
  initial_state: {mode: closed}
  task: *task
  seed: 2
# The same with the part-kind prior and, for this pull, its handle power (task.kind_prior.handle_power:
# the map also x P(handle)^1 from the shipped head's handle output; models/README.md).
train_so3_handle_prior:
  object: {family: storage_cabinet, seed: 3}
  pose: {translation: [0.2, -0.3, 0.4], rotation: !Uniform {}}
  initial_state: {mode: closed}
  task:
    mode: goal
    goal: open_door
    max_steps: 6
    kind_prior: {power: 0.125, min_points: 50, handle_power: 1.0}
  seed: 7
