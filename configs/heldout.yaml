# Held-out interactions for the critic's F1 and AUC and the map statistics (scripts/release.sh); the
# split comes from --split. Collected once, in z: `evaluate --data` moves each cloud to a pose drawn
# for its --setting, so the z and SO(3) columns score the same trials. 1000 clouds, so that every
# task has over 100 positives per split. Positives / negatives measured, test shapes: push door
# 621 / 1821, pull door 236 / 4007, push drawer 230 / 480, pull drawer 112 / 1204; test categories:
# 635 / 1549, 168 / 3569, 180 / 592, 217 / 1205. About 15 min per split with 2 workers on 2 cores,
# undisturbed (21 and 34 min beside two trainings).
settings: [z]
primitives: [pushing, pulling]
interactions: 32
observations: 1000
seed: 7
