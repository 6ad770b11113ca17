# Labelled clouds for the part-kind head (train's part_kind stage: configs/train_eqvafford_part_kind.yaml):
# the observations' per-point part kinds are the supervision, so few trials per cloud (the policy's
# data is configs/collect_pushpull_z.yaml's). z setting, train shapes of train categories, as the
# policy's data. About 0.3 s per observation on one core (32 trials: 1.45 s).
split: train
settings: [z]
primitives: [pushing, pulling]
interactions: 4
observations: 4000
seed: 3
