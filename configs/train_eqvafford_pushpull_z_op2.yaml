# EqvAfford on push/pull, z setting, on-policy round 2 (scripts/onpolicy_leg.sh 200 2;
# models/README.md): as configs/train_eqvafford_pushpull_z_op.yaml, but it goes on from round 1's
# run (runs/eqvafford_z_op) on the same data plus configs/collect_onpolicy_z2.yaml's trials,
# which round 1's checkpoint chose itself. Its own seed; 4x the interactions per step (below).
model: eqvafford
data: data/pushpull_z
init_from: runs/eqvafford_z_op/checkpoint.pt
primitives: [pushing, pulling]
steps: [1200, 600, 600, 0]
# 128 interactions per cloud, not 32: encoding the 8 clouds is most of a step (measured: the
# same ~2 s a step at 256 and at 1024). At 256, round 1's 1200 critic steps drew about 77k real
# negatives (8 clouds x ~8) from ~165k, each about half a time, and its critic still scored its
# own fixed-part negatives 0.58 (push) / 0.67 (pull), against 0.73 / 0.81 for positives, on its
# own training units.
batch_size: 1024
clouds_per_batch: 8
n_points: 1024
checkpoint_every_s: 120
val_every: 100
invalid_as_negative: true
adaptive_rounds: 0
affordance_points: 32  # random cloud points per batch cloud in the affordance targets, besides the trial points
seed: 3
