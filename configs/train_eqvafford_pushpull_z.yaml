# EqvAfford on push/pull, z setting: the first leg of the shipped checkpoint (scripts/release.sh,
# into runs/eqvafford_z; models/README.md), from fresh weights, with 2 adaptive rounds of its own
# critic appended to the data.
model: eqvafford
data: data/pushpull_z
primitives: [pushing, pulling]
steps: [1800, 500, 500, 0]
batch_size: 256
clouds_per_batch: 8
n_points: 1024
checkpoint_every_s: 120
val_every: 100
invalid_as_negative: true
adaptive_rounds: 2
adaptive_observations: 40
seed: 0
