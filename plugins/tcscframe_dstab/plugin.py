"""Registration of the ``dstab-lmi`` synthesiser."""

from tcscframe import hookimpl

from .synthesiser import DStabilityLmi


@hookimpl
def tcsc_register_synthesisers():
    return [DStabilityLmi]
