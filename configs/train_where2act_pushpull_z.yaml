# The Where2Act baseline on push/pull, z setting, first leg (scripts/release.sh, into runs/where2act_z).
# Its checkpoint is not shipped; its adaptive rounds are part of the shipped baseline's data, which
# configs/train_where2act_pushpull_z_v2.yaml trains on (models/README.md).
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
# Built without the points' own xyz at the finest PointNet++ level, the architecture that chose its
# adaptive rounds, so the recipe reproduces that data (the default, xyz, is the shipped baseline's).
model_config: {backbone.point_input: none, backbone.norm: layer, backbone.xyz_features: false, input_frame: world}
seed: 0
