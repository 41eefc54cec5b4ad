"""Step 1: the background filter, fixed threshold and learnt per-sensor background."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms.classification.ir_direction import BackgroundFilter
from sensors.formats.irlog import IRLog

from tests.algorithms.classification.ir_direction.helpers import rig


def test_background_filter_fixed_and_learned():
    log = IRLog(np.array([0.0, 0.0, 0.1, 0.1, 0.2]), np.array(["a", "b", "a", "b", "a"], dtype=object),
                np.array([3.8, 2.9, 2.0, 0.5, 6.0]), np.full(5, np.nan))
    fixed = BackgroundFilter("fixed").transform(log)
    assert fixed.range_m.tolist() == [2.9, 2.0]          # wall above 12 ft, 0.5 and 6.0 out of the valid interval
    empty = IRLog(np.array([0.0, 0.0, 0.1, 0.1]), np.array(["a", "b", "a", "b"], dtype=object),
                  np.array([3.8, 3.0, 3.82, 3.02]), np.full(4, np.nan))
    learned = BackgroundFilter("learned", margin_m=0.3).fit(empty)
    assert learned.background_m_["a"] == pytest.approx(3.81)
    assert learned.transform(log).range_m.tolist() == [2.0]   # b's 2.9 is within 0.3 m of its 3.01 m background
    with pytest.raises(RuntimeError):
        BackgroundFilter("learned").transform(log)
    with pytest.raises(ValueError):
        BackgroundFilter("bogus")


def test_learning_from_the_first_seconds_only():
    # the wall at 3.8 m for 1 s, then a person at 2.0 m: learning from the first second keeps the person
    log = IRLog(np.array([0.0, 0.5, 1.0, 1.5, 2.0]), np.array(["a"] * 5, dtype=object),
                np.array([3.8, 3.8, 3.8, 2.0, 2.0]), np.full(5, np.nan))
    f = BackgroundFilter("learned", learn_s=1.0).fit(log)
    assert f.background_m_["a"] == pytest.approx(3.8)
    assert f.fit_transform(log).range_m.tolist() == [2.0, 2.0]


def test_from_rig_takes_the_valid_interval():
    r = rig()
    f = BackgroundFilter.from_rig(r)
    assert f.valid_range_m == (r.ir_model.min_range_m, r.ir_model.max_range_m)
