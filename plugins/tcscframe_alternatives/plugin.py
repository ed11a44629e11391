"""Registration of the alternative synthesisers."""

from tcscframe import hookimpl

from .baselines import LinearQuadraticGaussian, MixedSensitivityHinf
from .coordinated import Coordinated
from .fixed_order import FixedOrder
from .leadlag import ResidueLeadLag


@hookimpl
def tcsc_register_synthesisers():
    return [ResidueLeadLag, FixedOrder, MixedSensitivityHinf, LinearQuadraticGaussian,
            Coordinated]
