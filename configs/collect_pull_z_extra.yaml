# Extra offline random data for pulling only (z setting, train shapes of train categories), run by
# scripts/pull_leg.sh and merged into both models' training data. Pull positives are the scarcest
# in the random push/pull data (819 of 2828 after the first leg: random pulls succeed about 2.3 % of
# the time, pushes about 5.7 %). Its own seed, so no unit repeats run 0's.
split: train
settings: [z]
primitives: [pulling]
interactions: 32
observations: 1800
seed: 2
