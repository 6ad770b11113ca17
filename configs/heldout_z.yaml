# Held-out interactions for the critic's F1 (z setting); the split comes from --split.
settings: [z]
primitives: [pushing, pulling]
interactions: 32
observations: 60
seed: 7
