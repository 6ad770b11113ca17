"""The shared input checks."""

import numpy as np
import pytest

from eqv_planner.decide.clearance import ClearanceConfig
from eqv_planner.learning.part_kind import KindPrior
from eqv_planner.validation import is_real


@pytest.mark.parametrize("value,expected", [(1, True), (0.25, True), (10**400, True), (np.float64(0.5), True),
                                            (True, False), ("0.1", False), (None, False), (float("nan"), False),
                                            (float("inf"), False), (-float("inf"), False)])
def test_is_real_takes_finite_numbers_only(value, expected):
    assert is_real(value) is expected


def test_the_configs_read_it_alike():
    # A YAML true or a quoted number is refused by every field that takes a number.
    for make in (lambda v: ClearanceConfig(margin=v), lambda v: ClearanceConfig(sweep_margin=v),
                 lambda v: ClearanceConfig(hidden_limit=v), lambda v: KindPrior(part_kind="door", power=v),
                 lambda v: KindPrior(part_kind="door", handle_power=v)):
        for bad in (True, "0.01", float("nan")):
            with pytest.raises(ValueError, match="="):
                make(bad)
        make(0.01)
