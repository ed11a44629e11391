"""Studies and sweeps: many experiments from one YAML, each a normal run.

The operating-point grids and the specification of robustness maps are configuration
(:mod:`tcscframe.config`), the maps stage and the executors that evaluate maps and studies
(in-process, a local process pool, a Dask cluster) are part of the run
(:mod:`tcscframe.run.maps`, :mod:`tcscframe.run.executors`). The submodules are imported on use:

- :mod:`.spec` — the study file's schema and the combinations it names;
- :mod:`.runner` — one combination as a normal experiment run, in a child process when it has a
  wall-time limit;
- :mod:`.table` — the comparison table (``study.md``, ``study.csv``, ``study.json``) and the
  ranking figure;
- :mod:`.folder` — the study's output folder: claimed only when no file of the user's is in it;
- :mod:`.study` — the study driver behind ``tcscframe study``.
"""
