# Offline random data for the push / pull tasks, z setting, train shapes of train categories.
split: train
settings: [z]
primitives: [pushing, pulling]
interactions: 32
observations: 2200
seed: 1
