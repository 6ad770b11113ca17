# Benchmark v2's offline random data (scripts/release2.sh data): the push / pull tasks in the z
# setting on the training categories' train shapes, at Where2Act's friction (Coulomb 4 on gripper
# and object surfaces, its SAPIEN scenes'). Measured on its first 64 clouds: 3.2 s a cloud with 2
# workers on 2 cores, 1.3 positives a cloud (4 % of trials: 55 % start in collision, 10 % touch
# something else first), so 5000 clouds take about 4.5 h (the stage resumes across sittings) and
# give about 6,500 positives; Where2Act's offline scale (10,000 per primitive) needs about 15,000
# clouds, or the adaptive rounds on top (release 1's EqvAfford: 4021 push / 4176 pull positives
# with its rounds). Interaction points: 70 % on movable parts (movable_share, the default; Where2Act
# samples movable pixels only): the trials on fixed parts are the critic's carcass negatives, which
# the deployed protocol needs (it takes its top point over the whole cloud).
split: train
settings: [z]
primitives: [pushing, pulling]
interactions: 32
observations: 5000
seed: 21
physics: {friction: 4.0}
