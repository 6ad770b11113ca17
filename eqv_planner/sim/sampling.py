"""Where2Act's random action rule: approach uniform on the hemisphere into the surface, random
roll. Used by data collection and the rollout benchmark."""

import numpy as np

from eqv_planner.types import PRIMITIVES


def random_unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def where2act_rotation(*, n_W: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """R_WG whose z_G (approach) is uniform on the hemisphere pointing into the surface of
    outward normal n_W, with a uniformly random roll about z_G."""
    z = random_unit(rng)
    if z @ n_W > 0:
        z = -z
    while True:  # Where2Act resamples the second axis while it is nearly parallel to the first
        x = random_unit(rng)
        if abs(x @ z) < 0.99:
            break
    x = x - (x @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def random_primitive(rng: np.random.Generator) -> str:
    return PRIMITIVES[int(rng.integers(len(PRIMITIVES)))]


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """Uniform on SO(3): a normalised Gaussian quaternion."""
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
