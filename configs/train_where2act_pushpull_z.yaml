# The Where2Act baseline on push/pull, z setting (the released checkpoint's recipe; see models/README.md).
model: where2act
data: data/pushpull_z
primitives: [pushing, pulling]
steps: [2400, 700, 700, 0]
batch_size: 256
clouds_per_batch: 8
n_points: 1024
checkpoint_every_s: 120
val_every: 100
invalid_as_negative: true
adaptive_rounds: 2
adaptive_observations: 40
# Built as it was trained on 2026-12-16, before the points' own xyz joined the finest PointNet++
# level (the default since): its adaptive rounds are part of the baseline's data.
model_config: {backbone.point_input: none}
seed: 0
