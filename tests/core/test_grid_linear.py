"""affine_form (tcscframe.grid.components.linear): a linear block is its state-space form
(f and h of the block at random points, 1e-12); a block with an active limit or a saturation
is refused."""

import numpy as np
import pytest

from tcscframe.errors import ModelError
from tcscframe.grid.components.exciters import SEXS
from tcscframe.grid.components.linear import affine_form
from tcscframe.grid.components.pst_controls import PSTDCExciter, PSTSimpleExciter


def test_a_linear_block_is_its_state_space_form():
    # smpexc with a transducer and a lead-lag, no limits: three states, linear
    block = PSTSimpleExciter("G1.exc", 0.02, 200.0, 0.05, 10.0, 1.0)
    n_x = len(block.states)
    form = affine_form(block, np.full(n_x, 1.1), np.array([1.0, 1.05, 0.01]))
    rng = np.random.default_rng(4)
    for _ in range(5):
        x, u = rng.uniform(-2, 2, n_x), rng.uniform(-2, 2, 3)
        assert form.rates(x, u) == pytest.approx(block.f(x, u), rel=1e-12, abs=1e-9)
        assert form.C @ x + form.D @ u + form.d == pytest.approx(block.h(x, u), rel=1e-12,
                                                                 abs=1e-12)


def test_limits_and_saturation_are_not_linear():
    # SEXS at its upper limit 2 (Efd = 3 pushes outwards): the non-windup hold acts
    limited = SEXS("G1.SEXS", 0.0, 0.0, 200.0, 0.05, 0.0, 2.0)
    with pytest.raises(ModelError, match="G1.SEXS is not linear"):
        affine_form(limited, [1.95], [1.0, 1.02, 0.0])
    saturated = PSTDCExciter("G1.DC1", 1, 0.0, 30, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9267,
                             0.07, 5.2356, 0.91, 0.03, 1.0)
    n_x = len(saturated.states)
    with pytest.raises(ModelError, match="not linear"):
        affine_form(saturated, np.full(n_x, 2.0), [1.0, 1.05, 0.0])
