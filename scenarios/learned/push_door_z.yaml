# Learned single action: push a half-open microwave door (z setting).
z:
  object: {family: microwave, seed: 0, params: {handle: bar_v}}
  pose: {translation: [0.6, 0.3, 0.0], rotation: !Rpy {deg: [0, 0, 60]}}
  initial_state: {q: {door_1_joint: 0.9}}
  task: {mode: goal, goal: close_door, primitive: pushing, max_steps: 3}
  seed: 1
