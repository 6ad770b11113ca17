model: eqvafford
data: data/pushpull_z
primitives: [pushing, pulling]
steps: [800, 0, 0, 0]
batch_size: 1024
clouds_per_batch: 8
n_points: 1024
checkpoint_every_s: 300
val_every: 100
invalid_as_negative: true
adaptive_rounds: 0
seed: 5
flip_negatives: false
