"""Registers the matpower-case plant."""

from tcscframe import hookimpl

from .plant import MatpowerCasePlant


@hookimpl
def tcsc_register_plants():
    return [MatpowerCasePlant]
