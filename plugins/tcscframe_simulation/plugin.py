"""Registration of the built-in simulators."""

from tcscframe import hookimpl

from .simulator import ScipyDaeSimulator


@hookimpl
def tcsc_register_simulators():
    return [ScipyDaeSimulator]
