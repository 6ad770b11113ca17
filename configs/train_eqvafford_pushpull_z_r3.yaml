# EqvAfford on push/pull, z setting, the more-pulls leg (scripts/pull_leg.sh): goes on from the first
# leg's run (runs/eqvafford_z) on its data plus configs/collect_pull_z_extra.yaml's pulls, merged in
# as a new run, with 3 more adaptive rounds of its own critic. Its checkpoint is not shipped; its
# adaptive rounds are part of the shipped EqvAfford's data (models/README.md).
model: eqvafford
data: data/pushpull_z
init_from: runs/eqvafford_z/checkpoint.pt
primitives: [pushing, pulling]
steps: [1400, 1000, 400, 0]
batch_size: 256
clouds_per_batch: 8
n_points: 1024
checkpoint_every_s: 120
val_every: 100
invalid_as_negative: true
adaptive_rounds: 3
adaptive_observations: 50
adaptive_seed: 20000
seed: 1
