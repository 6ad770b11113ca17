# The part-kind head of models/eqvafford_pushpull_z_part_kind/, second of the three trainings of
# scripts/part_kind.sh: the first training's head (configs/train_eqvafford_part_kind.yaml, in
# runs/eqvafford_z_part_kind/) trained further on the same clouds with each kind's loss weighted by
# its share of the points^-1 (drawers are 15 % of them), so the rarer drawers are found, and a cosine
# rate down to 0, so the last step is not a noisy iterate. The policy's weights stay unchanged.
# Balance 1 was chosen over 0.5 on held-out clouds (docs/FINDINGS.md). About 1.5-2.2 s a step on one
# thread.
# Release 2's head (scripts/release2.sh part_kind) runs this recipe as it is, given its own
# start and labelled clouds (train --init-from, --data).
model: eqvafford
data: data/part_kind_z
init_from: runs/eqvafford_z_part_kind/checkpoint.pt
primitives: [pushing, pulling]
steps: [0, 0, 0, 0]
part_kind_steps: 1500
part_kind_balance: 1.0
lr_schedule: cosine
clouds_per_batch: 8
n_points: 1024
lr: 0.001
weight_decay: 0.00001
val_every: 250
val_batches: 8
checkpoint_every_s: 120
seed: 0
