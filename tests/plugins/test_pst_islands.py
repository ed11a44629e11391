"""A PST operating point whose lines out split the network: the load flow of the network
library names the islands before solving (one line), instead of a singular Jacobian."""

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
    assert "splits into 2 islands" in message and "bus53 alone (no slack bus)" in message
    assert "67 buses" in message and "slack bus65" in message
