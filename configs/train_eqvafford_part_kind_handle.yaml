# The part-kind head's handle output (models/eqvafford_pushpull_z_part_kind/), third of the three
# trainings of scripts/part_kind.sh: the balanced head (configs/train_eqvafford_part_kind_balanced.yaml,
# in runs/eqvafford_z_part_kind_balanced/) with P(handle) per point learned from its frozen features,
# on the same clouds: P(kind) and the policy's weights stay bit for bit. Whole clouds (2048 points,
# the size the head sees in episodes), 4 a step. About 1 s a step on one thread.
# Release 2's head (scripts/release2.sh part_kind) runs this recipe as it is, given its own
# start and labelled clouds (train --init-from, --data).
model: eqvafford
data: data/part_kind_z
init_from: runs/eqvafford_z_part_kind_balanced/checkpoint.pt
primitives: [pushing, pulling]
steps: [0, 0, 0, 0]
handle_steps: 1500
lr_schedule: cosine
clouds_per_batch: 4
n_points: 0
lr: 0.001
weight_decay: 0.00001
val_every: 250
val_batches: 8
checkpoint_every_s: 120
seed: 0
