"""Built-in tcscframe plugin package (tcscframe_simulation): nonlinear time-domain simulation.

- :class:`~tcscframe_simulation.simulator.ScipyDaeSimulator` (``scipy-dae``): the plant DAE with
  a linear controller in the loop, integrated by a stiff scipy solver, with events;
- :mod:`tcscframe_simulation.example_plants`: a single-machine plant with a TCSC and known
  small-signal answers, used by the tests, the benchmark and the documentation (not
  registered as a plant).
"""
