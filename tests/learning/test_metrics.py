"""The critic's classification figures: one F1 definition (plain and balanced) and ROC AUC."""

import numpy as np
import pytest

from eqv_planner.learning.metrics import auc, balanced_f1, confusion_counts, f1_score


def test_f1_is_the_harmonic_mean_of_precision_and_recall():
    rng = np.random.default_rng(1)
    label = rng.random(200) < 0.3
    pred = rng.random(200) < 0.5
    tp = np.sum(pred & label)
    precision, recall = tp / pred.sum(), tp / label.sum()
    assert f1_score(pred, label) == pytest.approx(2 * precision * recall / (precision + recall), rel=1e-12)
    assert f1_score(np.zeros(5, bool), np.zeros(5, bool)) == 0.0  # nothing to count
    assert f1_score(label, label) == 1.0


def test_balanced_f1_is_the_f1_of_a_one_to_one_subsample():
    # 10 positives, 8 caught; 100 negatives, 20 false alarms: a 1:1 subsample holds 2 of those.
    y = np.array([True] * 10 + [False] * 10)
    predicted = np.array([True] * 8 + [False] * 2 + [True] * 2 + [False] * 8)
    assert balanced_f1(8, 10, 20, 100) == pytest.approx(f1_score(predicted, y))
    np.testing.assert_allclose(balanced_f1(np.array([8, 10]), 10, np.array([20, 0]), 100), [f1_score(predicted, y), 1.0])


def test_auc_is_the_share_of_positive_negative_pairs_ranked_right():
    rng = np.random.default_rng(0)
    scores = np.round(rng.random(60), 1)  # many ties
    y = rng.random(60) < 0.4
    pos, neg = scores[y], scores[~y]
    pairs = (pos[:, None] > neg[None]).mean() + 0.5 * (pos[:, None] == neg[None]).mean()
    assert auc(scores, y) == pytest.approx(pairs)
    assert auc(y.astype(float), y) == 1.0 and auc(-y.astype(float), y) == 0.0
    assert auc(np.ones(60), y) == 0.5  # a constant critic ranks nothing
    assert auc(scores, np.ones(60, dtype=bool)) is None



def test_confusion_counts_threshold_the_scores():
    scores = np.array([0.9, 0.2, 0.7, 0.5, 0.1])
    y = np.array([True, True, False, False, False])
    assert [int(c) for c in confusion_counts(scores, y)] == [1, 2, 1, 3]  # 0.5 is not above 0.5
    assert [int(c) for c in confusion_counts(scores, y, threshold=0.15)] == [2, 2, 2, 3]
    tp, pos, fp, neg = confusion_counts(scores, y)
    assert balanced_f1(tp, pos, fp, neg) == pytest.approx(2 * 1 / (2 * 1 + 1 + 1 * 2 / 3))
