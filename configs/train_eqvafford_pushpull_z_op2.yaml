# EqvAfford on push/pull, z setting, on-policy round 2 (scripts/onpolicy_leg.sh 200 2;
# models/README.md): as configs/train_eqvafford_pushpull_z_op.yaml, but it goes on from round 1's
# run (runs/eqvafford_z_op) on the same data plus configs/collect_onpolicy_z2.yaml's trials,
# which round 1's checkpoint chose itself. Its own seed.
model: eqvafford
data: data/pushpull_z
init_from: runs/eqvafford_z_op/checkpoint.pt
primitives: [pushing, pulling]
steps: [1200, 600, 600, 0]
batch_size: 256
clouds_per_batch: 8
n_points: 1024
checkpoint_every_s: 120
val_every: 100
invalid_as_negative: true
adaptive_rounds: 0
affordance_points: 32  # random cloud points per batch cloud in the affordance targets, besides the trial points
seed: 3
