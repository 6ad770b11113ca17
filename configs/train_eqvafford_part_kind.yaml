# The part-kind head of the shipped EqvAfford (models/eqvafford_pushpull_z_part_kind/): the
# release's weights unchanged (no policy stage runs), plus a head with its own encoder, copied from
# the release's, trained on the per-point labels of configs/collect_part_kind_z.yaml's clouds (8 clouds
# of 1024 points a step). Evaluated with `evaluate --kind-prior 0.25`. About 1.5 s a step on one
# thread: run by scripts/part_kind.sh.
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
