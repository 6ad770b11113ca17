# Learned closed loop on a held-out category (tables with drawers): push an open drawer closed.
z:
  object: {family: table_with_drawers, seed: 2}
  pose: {translation: [0.0, 0.5, 0.0], rotation: !Rpy {deg: [0, 0, -30]}}
  initial_state: {mode: closed, q: {drawer_1_joint: 0.2}}
  task: {mode: goal, goal: close_drawer, max_steps: 4}
  seed: 2
