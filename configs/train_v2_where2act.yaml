# Release 2's Where2Act baseline (scripts/release2.sh train where2act): Where2Act's architecture
# (PointNet++ with bias-free shared MLPs and batch norm, coordinates as first-level features, the
# cloud and the actions in its upright camera frame) on benchmark v2's offline data, with the
# recipe, data and budget of configs/train_v2_eqvafford.yaml: the critic first, then critic, actor
# and affordance jointly (weights 1 / 1 / 100), 100 proposals, 2 adaptive rounds of its own critic.
# Differences from Where2Act, the same for both models: 256 interactions over 8 clouds a step
# (Where2Act: 32), invalid trials as negatives, 32 random points of each cloud in the affordance
# targets, 1024-point subsets of the 2048-point clouds the policy sees; PointNet++ centroids
# 512 / 128 / 32 / 8 (Where2Act: 10,000 points, 1024 / 256 / 64 / 16). Step time beside other work
# (load 4 on 2 cores): critic 4.8 s, joint 5-9 s, 1.6x EqvAfford's, so about 3 h idle: two sittings.
model: where2act
primitives: [pushing, pulling]
steps: [1500, 0, 0, 2500]
batch_size: 256
clouds_per_batch: 8
n_points: 1024
proposals: 100
checkpoint_every_s: 120
val_every: 100
invalid_as_negative: true
affordance_points: 32
adaptive_rounds: 2
adaptive_observations: 40
seed: 5
