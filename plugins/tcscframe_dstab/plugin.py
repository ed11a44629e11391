"""Registration of the D-stability LMI synthesisers (``dstab-lmi`` and the robust variants)."""

from tcscframe import hookimpl

from .robust import SYNTHESISERS
from .sequential import SequentialDStabilityLmi
from .targeted import TargetedDStabilityLmi
from .two_stage import DStabilityLmi


@hookimpl
def tcsc_register_synthesisers():
    return [DStabilityLmi, TargetedDStabilityLmi, SequentialDStabilityLmi, *SYNTHESISERS]
