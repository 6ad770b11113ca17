"""On-policy collection: a trained policy picks the trials and Drake labels them.

Where2Act's adaptive rounds score random orientations on the movable mask. What the evaluated
policy gets wrong is elsewhere: it acts at its top-affordance point over the whole cloud (no
mask), with its actor's best-scored proposal, and there it pushes the carcass, starts in
collision or misses the part. Those trials are negatives its critic has never seen, and its
successes are positives where its actor looks; so a unit's trials here are the policy's own
choices, spread over the top `policy_top_fraction` of its affordance map for variety.
Everything random comes from the unit's seeds, as for random collection.
"""

import numpy as np
import torch

from eqv_planner.decide.policy import Policy, orthonormal
from eqv_planner.learning.checkpoint import load_checkpoint
from eqv_planner.perception.observation import Observation
from eqv_planner.types import Action


def load_policy(*, config) -> Policy:
    """config.policy as a Policy; its training primitives must cover config.primitives (an
    untrained primitive embedding would pick trials at random while looking like a policy)."""
    try:
        model, meta = load_checkpoint(path=config.policy)
    except ValueError as err:
        raise ValueError(f"collect.policy={config.policy!r}: {err}") from None
    trained = (meta.get("train_config") or {}).get("primitives")
    if trained is not None and not set(config.primitives) <= set(trained):
        raise ValueError(f"collect.primitives={config.primitives}: collect.policy={config.policy!r} was trained "
                         f"for {trained} only; allowed: a subset of those")
    return Policy(model)


def policy_plan(*, config, task, observation: Observation, policy: Policy) -> list[tuple[int, Action, str]]:
    """config.interactions trials (point index, Action, "policy"): trial j's primitive from
    seed (config.seed, unit, j + 1), its point uniform among the policy's top points for that
    primitive, its orientation the best of config.policy_proposals actor samples by the critic."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # reductions split over threads round differently: same plan in any process
    try:
        return _plan(config, task, observation, policy)
    finally:
        torch.set_num_threads(threads)


def _plan(config, task, observation: Observation, policy: Policy) -> list[tuple[int, Action, str]]:
    K = config.interactions
    primitives, draws = [], []
    for j in range(K):
        rng = np.random.default_rng([config.seed, task.index, j + 1])
        primitives.append(config.primitives[int(rng.integers(len(config.primitives)))])
        draws.append(rng.random())
    enc = policy.encode(observation)
    n_top = max(1, int(np.ceil(config.policy_top_fraction * len(observation.p_W))))
    top = {p: np.argsort(-policy.affordance(enc, p), kind="stable")[:n_top] for p in set(primitives)}
    point_index = np.array([top[p][min(int(d * n_top), n_top - 1)] for p, d in zip(primitives, draws)])
    seed = int(np.random.default_rng([config.seed, task.index, 0, 1]).integers(1 << 31))
    R, s = policy.score_proposals(enc, point_index=point_index, primitive=primitives,
                                  proposals=config.policy_proposals, seed=seed)
    best = np.argmax(s, axis=1)
    return [(int(k), Action(p_W=observation.p_W[k], R_WG=orthonormal(R[j, best[j]]), primitive=primitives[j]), "policy")
            for j, k in enumerate(point_index)]
