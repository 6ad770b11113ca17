# The shipped Where2Act baseline (models/where2act_pushpull_z/), from fresh weights, with the points'
# own coordinates fed to the finest PointNet++ feature-propagation step (backbone.point_input: xyz,
# the default, as PointNet++ segmentation does): without them its per-point features collapse to one
# vector in training and its critic never learns (docs/FINDINGS.md). On its data as it is after
# scripts/pull_leg.sh (the random runs and the adaptive rounds of the baseline's first and
# more-pulls legs).
model: where2act
# As it was built: per-point LayerNorm, no coordinates as first-level features, world-frame input
# (the defaults now follow Where2Act: batch norm, coordinates as features, the upright camera frame).
model_config: {backbone.norm: layer, backbone.xyz_features: false, input_frame: world}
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
