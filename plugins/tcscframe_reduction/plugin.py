"""Registration of the order-reduction plugins."""

from tcscframe import hookimpl

from .reducers import (BalancedTruncation, ClosedLoopWeightedTruncation,
                       FrequencyLimitedBalancedTruncation, Residualisation)
from .slicot import SlicotBalancedTruncation


@hookimpl
def tcsc_register_reducers():
    return [BalancedTruncation, Residualisation, FrequencyLimitedBalancedTruncation,
            ClosedLoopWeightedTruncation, SlicotBalancedTruncation]
