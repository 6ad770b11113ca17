# Learned closed loop: open the drawer by 15 cm, object rotated arbitrarily in SO(3), with the
# shipped EqvAfford checkpoint (observe -> affordance -> proposals -> plan -> execute, repeated).
so3:
  object: {family: drawer_chest, seed: 0, params: {rows: 1, cols: 1, handle: bar_h}}
  pose: {translation: [0.5, -0.4, 1.2], rotation: !Uniform {}}
  initial_state: {mode: closed}
  task: {mode: goal, goal: open_drawer, max_steps: 8}
  seed: 3
