# On-policy data (eqv_planner/data/onpolicy.py): the first leg's EqvAfford checkpoint (the
# release before the on-policy one; scripts/release.sh, runs/eqvafford_z) picks every trial
# the way it acts when evaluated (top-affordance points over the whole cloud, its best-scored
# proposal), on train shapes of train categories in the z setting; Drake labels them. Its
# mistakes (carcass points, start poses in collision, misses) become the critic's negatives.
# Its own seed, so no unit repeats the random runs' (seeds 1 and 2).
split: train
settings: [z]
primitives: [pushing, pulling]
interactions: 32
observations: 1000
seed: 3
policy: runs/eqvafford_z/checkpoint.pt
policy_top_fraction: 0.05
policy_proposals: 100
