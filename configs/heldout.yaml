# Held-out interactions for the critic's F1 and the map statistics (scripts/release.sh); the split
# comes from --split. Collected once, in z: `evaluate --data` moves each cloud to a pose drawn for
# its --setting, so the z and SO(3) columns score the same trials. 1000 clouds: about 750 push-door,
# 230 push-drawer, 220 pull-door and 65 pull-drawer positives (the scarcest class sets the interval).
settings: [z]
primitives: [pushing, pulling]
interactions: 32
observations: 1000
seed: 7
