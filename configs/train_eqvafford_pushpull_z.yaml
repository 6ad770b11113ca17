# EqvAfford on push/pull, z setting (the released checkpoint's recipe; see models/README.md).
model: eqvafford
data: data/pushpull_z
primitives: [pushing, pulling]
steps: [800, 300, 300, 0]
batch_size: 256
clouds_per_batch: 8
n_points: 1024
checkpoint_every_s: 120
val_every: 100
seed: 0
