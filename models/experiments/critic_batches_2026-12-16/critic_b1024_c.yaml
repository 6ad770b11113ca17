model: eqvafford
data: data/pushpull_z
init_from: models/eqvafford_pushpull_z/checkpoint.pt
primitives: [pushing, pulling]
steps: [600, 0, 0, 0]
batch_size: 1024
clouds_per_batch: 8
n_points: 1024
checkpoint_every_s: 300
val_every: 100
invalid_as_negative: true
flip_fraction: 0.25
adaptive_rounds: 0
seed: 6
