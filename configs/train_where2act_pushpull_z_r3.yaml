# The Where2Act baseline on push/pull, z setting, the more-pulls leg (scripts/pull_leg.sh): goes on
# from the baseline's first leg (runs/where2act_z) on its data plus configs/collect_pull_z_extra.yaml's
# pulls, merged in as a new run, with 3 more adaptive rounds of its own critic. Its checkpoint is not
# shipped; its adaptive rounds are part of the shipped baseline's data (models/README.md).
model: where2act
data: data/pushpull_z_where2act
init_from: runs/where2act_z/checkpoint.pt
primitives: [pushing, pulling]
steps: [2400, 1000, 500, 0]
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
