"""Registers the Kundur two-area plant."""

from tcscframe import hookimpl

from .plant import KundurTwoArea


@hookimpl
def tcsc_register_plants():
    return [KundurTwoArea]
