"""Registration of the robust D-stability synthesisers."""

from tcscframe import hookimpl

from .synthesisers import SYNTHESISERS


@hookimpl
def tcsc_register_synthesisers():
    return list(SYNTHESISERS)
