# On-policy data, round 2 (scripts/onpolicy_leg.sh 200 2): as configs/collect_onpolicy_z.yaml,
# but the trials are chosen by round 1's EqvAfford (runs/eqvafford_z_op), so its own mistakes
# become the critic's negatives. Its own seed, so no unit repeats an earlier run's (seeds 1-3).
split: train
settings: [z]
primitives: [pushing, pulling]
interactions: 32
observations: 1000
seed: 4
policy: runs/eqvafford_z_op/checkpoint.pt
policy_top_fraction: 0.05
policy_proposals: 100
