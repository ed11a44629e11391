"""Configuration beside the experiment's schema (:mod:`tcscframe.schema`): operating-point
grids (:mod:`.grids`, expanded before validation) and the specification of robustness maps
(:mod:`.maps`). Nothing here runs anything: the maps stage is :mod:`tcscframe.run.maps`."""
