"""Registers the matpower-case and psse-case plants."""

from tcscframe import hookimpl

from .plant import MatpowerCasePlant
from .psse import PsseCasePlant


@hookimpl
def tcsc_register_plants():
    return [MatpowerCasePlant, PsseCasePlant]
