"""Input checks shared by the stages: they raise ValueError naming the field and the value."""

import numpy as np


def is_real(value) -> bool:
    """A finite int or float, not a bool (YAML's true is no number) and not a string."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    return isinstance(value, int) or bool(np.isfinite(value))  # an int is finite, however large


def check_rotation(R: np.ndarray, *, field_name: str) -> np.ndarray:
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"{field_name} has shape {R.shape}; expected (3, 3)")
    if not np.all(np.isfinite(R)):
        raise ValueError(f"{field_name} has non-finite entries: {R.tolist()}")
    err = np.abs(R.T @ R - np.eye(3)).max()
    if err > 1e-6 or np.linalg.det(R) < 0:
        raise ValueError(
            f"{field_name} is not a rotation matrix (|RᵀR - I| = {err:.2e}, det = {np.linalg.det(R):.3f}); "
            "expected orthonormal with det +1"
        )
    return R


def check_pose(X, *, field_name: str):
    """X: a pydrake RigidTransform with a finite translation and a proper rotation. Drake is imported
    here, not at the top: the learning layer uses this module and imports no Drake."""
    from pydrake.math import RigidTransform

    if not isinstance(X, RigidTransform):
        raise ValueError(f"{field_name} is a {type(X).__name__}; expected a pydrake RigidTransform")
    p = X.translation()
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{field_name} has a non-finite translation {p.tolist()}")
    check_rotation(X.rotation().matrix(), field_name=f"{field_name}.rotation")
    return X
