# The release's affordance module trained 600 more steps on its own critic, seed 8; affordance_top_points 4; tried, not shipped (RESULTS.md).
model: eqvafford
data: data/pushpull_z
init_from: models/eqvafford_pushpull_z/checkpoint.pt
primitives: [pushing, pulling]
steps: [0, 0, 600, 0]
batch_size: 256
clouds_per_batch: 8
n_points: 1024
checkpoint_every_s: 120
val_every: 100
invalid_as_negative: true
adaptive_rounds: 0
affordance_points: 32
affordance_top_points: 4
seed: 8
