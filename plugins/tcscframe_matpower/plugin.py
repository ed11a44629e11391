"""Registers the matpower-case and psse-case plants."""

from tcscframe import hookimpl

from .plant import MatpowerCasePlant, PsseCasePlant


@hookimpl
def tcsc_register_plants():
    return [MatpowerCasePlant, PsseCasePlant]
