# The part-kind head of models/eqvafford_pushpull_z_part_kind/, first of the three trainings of
# scripts/part_kind.sh: the shipped EqvAfford's weights unchanged (no policy stage runs), plus a head
# with its own encoder, copied from the policy's, trained on the per-point labels of
# configs/collect_part_kind_z.yaml's clouds (8 clouds of 1024 points a step, a constant rate). About
# 1.5 s a step on one thread.
# Release 2's head (scripts/release2.sh part_kind) runs this recipe as it is, given its own
# start and labelled clouds (train --init-from, --data).
model: eqvafford
data: data/part_kind_z
init_from: models/eqvafford_pushpull_z/checkpoint.pt
primitives: [pushing, pulling]
steps: [0, 0, 0, 0]
part_kind_steps: 3000
clouds_per_batch: 8
n_points: 1024
lr: 0.001
weight_decay: 0.00001
val_every: 250
val_batches: 8
checkpoint_every_s: 120
seed: 0
