# Learned closed loop: open a cabinet door by 30°, object rotated arbitrarily in SO(3).
so3:
  object: {family: storage_cabinet, seed: 3}
  pose: {translation: [0.2, -0.3, 0.4], rotation: !Uniform {}}
  initial_state: {mode: closed}
  task: {mode: goal, goal: open_door, max_steps: 6}
  seed: 7
