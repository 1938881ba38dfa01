"""Numbers shown at what was resolved (formatting.py)."""

from __future__ import annotations

import math

import pytest

from adaptive_audit.formatting import rounded


@pytest.mark.parametrize(("value", "spec", "floor", "shown"), [
    (0.0389221438, ".3g", 0.0, "0.0389"),
    (0.3, ".2e", 1e-12, "3.00e-01"),
    (1.41e-16, ".2e", 1e-12, "0 (to 1e-12)"),  # rounding noise: the bound, not its digits
    (-8.3e-13, "+.1e", 1e-10, "0 (to 1e-10)"),  # signed noise too
    (1e-12, ".2g", 1e-12, "1e-12"),  # the floor itself is resolved
    (3e-9, ".3g", 1e-6, "0 (to 1e-6)"),  # the bound written as one writes it
    (3e-9, ".3g", 5e-7, "0 (to 5e-7)"),
    (math.inf, ".3g", 1e-6, "inf"),
    (math.nan, ".3g", 1e-6, "nan"),
])
def test_values_below_the_floor_show_the_bound(value, spec, floor, shown):
    assert rounded(value, spec, floor=floor) == shown


@pytest.mark.parametrize("floor", [-1e-6, math.nan])
def test_a_floor_that_is_no_bound_is_refused(floor):
    with pytest.raises(ValueError, match="`floor` must be a non-negative number"):
        rounded(0.1, floor=floor)
