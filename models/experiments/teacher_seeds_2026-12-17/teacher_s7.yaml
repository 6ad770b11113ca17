# The release's affordance module refitted to the no-flip model's critic (runs/heads_b1024_b,
# models/experiments/critic_batches_2026-12-16/heads_b1024_b.yaml), seed 7; tried, not shipped (RESULTS.md).
model: eqvafford
data: data/pushpull_z
init_from: models/eqvafford_pushpull_z/checkpoint.pt
affordance_teacher: runs/heads_b1024_b/checkpoint.pt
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
seed: 7
