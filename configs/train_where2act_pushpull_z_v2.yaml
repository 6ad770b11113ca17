# The Where2Act baseline again, from scratch, with the points' own coordinates fed to the finest
# PointNet++ feature-propagation step (pointnet2.point_input: xyz, the default since 2026-12-16,
# as PointNet++ segmentation does). Without them the released baseline's per-point features
# collapsed to one vector in training and its critic never learned (models/README.md). On its
# data as it is after scripts/pull_leg.sh (the first leg's, more pulls, its 3 adaptive rounds).
model: where2act
data: data/pushpull_z_where2act
primitives: [pushing, pulling]
steps: [1800, 500, 500, 0]
batch_size: 256
clouds_per_batch: 8
n_points: 1024
checkpoint_every_s: 120
val_every: 100
invalid_as_negative: true
adaptive_rounds: 0
seed: 3
