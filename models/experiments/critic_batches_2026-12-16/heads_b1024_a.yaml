model: eqvafford
data: data/pushpull_z
init_from: runs/critic_b1024_a/checkpoint.pt
primitives: [pushing, pulling]
steps: [0, 600, 600, 0]
batch_size: 256
clouds_per_batch: 8
n_points: 1024
checkpoint_every_s: 120
val_every: 100
invalid_as_negative: true
adaptive_rounds: 0
affordance_points: 32
seed: 7
