"""A PST operating point whose lines out split the network: the buses cut off are named before
any load flow (one line), instead of a singular Jacobian; the network library's own island
check (tests/core/test_grid_*.py) backs it up for networks built without the plant."""

from __future__ import annotations

import pytest

from tcscframe.errors import ModelError
from tcscframe.types import OperatingPoint
from tcscframe_pst.plant import PstCasePlant


def test_a_line_out_that_isolates_a_generator_bus_names_the_island():
    plant = PstCasePlant({"file": "data16m"})
    with pytest.raises(ModelError) as error:
        plant.equilibrium(OperatingPoint("g1-cut", {"lines_out": ["2-53"]}))
    message = str(error.value)
    assert "\n" not in message
    assert "operating point 'g1-cut'" in message
    assert "bus 53 is isolated" in message and "swing bus" in message
