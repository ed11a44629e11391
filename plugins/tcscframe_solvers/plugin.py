"""Registration of the built-in SDP solver backends."""

from tcscframe import hookimpl

from .backends import BACKENDS


@hookimpl
def tcsc_register_solver_backends():
    return list(BACKENDS)
