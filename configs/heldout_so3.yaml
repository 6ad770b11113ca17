# Held-out interactions for the critic's F1 (so3 setting); the split comes from --split.
settings: [so3]
primitives: [pushing, pulling]
interactions: 32
observations: 60
seed: 7
