# Release 2's EqvAfford (scripts/release2.sh train eqvafford): the paper's method on benchmark v2's
# offline data (configs/collect_v2_pushpull_z.yaml, _pull_z.yaml and _push_z.yaml merged: friction
# 4, the z setting, about 10,000 positives per primitive), trained as Where2Act
# and the paper train: the critic first, then critic, actor and affordance jointly through the
# encoder (weights 1 / 1 / 100), 100 actor proposals for the actor loss and the affordance target,
# 2 adaptive rounds of its own critic. The baseline (configs/train_v2_where2act.yaml) gets the same
# data, steps, batches, proposals and rounds.
# Differences from the published recipe, the same for both models: 256 interactions over 8 clouds a
# step (Where2Act: 32), invalid trials as negatives, 32 random points of each cloud in the affordance
# targets (the deployed policy takes its top point over the whole cloud), 1024-point subsets of the
# 2048-point clouds the policy sees (2048 costs 2-3x the step time; EqvAfford scored no better on
# 1024-point clouds, docs/FINDINGS.md). The encoder keeps its static coordinate graph with k 16
# (published: a graph recomputed on features, k 20): the dynamic graph gave no gain at 1.4x the cost.
# Step time measured beside other work (load 4 on 2 cores): critic 2.4 s, joint 3-6 s; on an idle
# machine about half, so about 2 h in all (the stage resumes).
model: eqvafford
primitives: [pushing, pulling]
steps: [1500, 0, 0, 2500]
batch_size: 256
clouds_per_batch: 8
n_points: 1024
proposals: 100
checkpoint_every_s: 120
val_every: 100
invalid_as_negative: true
affordance_points: 32
adaptive_rounds: 2
adaptive_observations: 40
seed: 5
