# The "more pulls" experiment (scripts/pull_leg.sh): extra offline random data for pulling only (z setting, train shapes of train
# categories). Pull positives were the scarcest in the first run (819 of 2828; random pulls
# succeed ~2.3 % of the time vs ~5.7 % for pushes). Its own seed, so no unit repeats run 0's.
split: train
settings: [z]
primitives: [pulling]
interactions: 32
observations: 1800
seed: 2
