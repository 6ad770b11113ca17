# EqvAfford on push/pull, z setting: the last leg of the shipped checkpoint (scripts/onpolicy_leg.sh,
# into runs/eqvafford_z_op; models/README.md). It goes on from the first leg's run (runs/eqvafford_z)
# on its data, the more-pulls data and configs/collect_onpolicy_z.yaml's trials, which that
# checkpoint chose itself (merged in as a new run). No adaptive rounds: the on-policy run plays their
# part, with the policy's own points and proposals instead of random orientations on the movable
# mask. The affordance stage also fits random points of each cloud: the policy takes its top point
# over the whole cloud, most of which no trial touched.
model: eqvafford
data: data/pushpull_z
init_from: runs/eqvafford_z/checkpoint.pt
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
seed: 2
