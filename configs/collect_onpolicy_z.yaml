# On-policy data (eqv_planner/data/onpolicy.py) for the shipped EqvAfford's last training leg: the
# first leg's checkpoint (runs/eqvafford_z, made by scripts/release.sh) picks every trial the way it
# acts when evaluated (a point among its top 5 % of affordance over the whole cloud, its best-scored
# of 100 proposals there), on train shapes of train categories in the z setting; Drake labels them.
# Its mistakes (carcass points, start poses in collision, misses) become the critic's negatives.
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
