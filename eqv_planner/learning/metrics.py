"""Classification figures of the critic: F1 (plain, and at a 1:1 class balance) and ROC AUC; the
threshold below which an encoder's features count as collapsed.

numpy only: training's validation and evaluation's held-out figures use the same definitions.
"""

import numpy as np

# A feature spread over points (learning.pointnet2.spread) below this is reported as a collapse.
# Measured on 4 held-out clouds: fresh models 0.03 (baseline) and 0.53 (EqvAfford), the released
# EqvAfford 1.4, the released baseline 1.8e-5.
COLLAPSED = 1e-3


def f1_from_counts(tp, fn, fp):
    """F1 = 2 tp / (2 tp + fn + fp), 0 where there is nothing to count. fp may be a weighted
    count (balanced_f1). Works on scalars and arrays alike (elementwise)."""
    return 2 * tp / np.maximum(2 * tp + fn + fp, 1e-12)


def f1_score(pred: np.ndarray, label: np.ndarray) -> float:
    """F1 of boolean predictions pred (n,) against labels label (n,)."""
    pred, label = np.asarray(pred, dtype=bool), np.asarray(label, dtype=bool)
    tp = float(np.sum(pred & label))
    return float(f1_from_counts(tp, float(np.sum(~pred & label)), float(np.sum(pred & ~label))))


def balanced_f1(tp, positives, fp, negatives):
    """F1 at a 1:1 class balance: the negatives' false positives weighted by positives/negatives
    (the expectation of subsampling the negatives, without its noise). Works on arrays."""
    return f1_from_counts(tp, positives - tp, fp * positives / np.maximum(negatives, 1))


def confusion_counts(scores: np.ndarray, y: np.ndarray, *, threshold: float = 0.5) -> list:
    """[tp, positives, fp, negatives] of scores (n,) > threshold against labels y (n,) bool."""
    s = np.asarray(scores) > threshold
    y = np.asarray(y, dtype=bool)
    return [np.sum(s & y), np.sum(y), np.sum(s & ~y), np.sum(~y)]


def auc(scores: np.ndarray, y: np.ndarray) -> float | None:
    """Area under the ROC curve of scores (n,) for labels y (n,) bool (ties count half): the
    chance that a positive outscores a negative. What best-of-K selection needs, whatever the
    calibration; None without both classes."""
    scores, y = np.asarray(scores, dtype=float), np.asarray(y, dtype=bool)
    P, N = int(y.sum()), int((~y).sum())
    if P == 0 or N == 0:
        return None
    order = np.sort(scores)
    ranks = (np.searchsorted(order, scores, "left") + np.searchsorted(order, scores, "right") + 1) / 2.0
    return float((ranks[y].sum() - P * (P + 1) / 2) / (P * N))
