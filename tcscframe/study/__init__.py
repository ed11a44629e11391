"""Studies and sweeps: many experiments from one YAML, operating-point grids, robustness maps and
the executors that run them (in-process, a local process pool, a Dask cluster).

The submodules are imported on use (:mod:`tcscframe.schema` imports :mod:`.grids` for the grid
syntax, which must stay free of the heavier study machinery):

- :mod:`.grids` — the compact operating-point grid syntax and its expansion;
- :mod:`.maps` — robustness maps (minimum damping over a 2-D grid of operating points);
- :mod:`.spec` — the study file's schema and the combinations it names;
- :mod:`.runner` — one combination as a normal experiment run, in a child process when it has a
  wall-time limit;
- :mod:`.executors` — where the work runs;
- :mod:`.table` — the comparison table (``study.md``, ``study.csv``, ``study.json``) and the
  ranking figure;
- :mod:`.folder` — the study's output folder: claimed only when no file of the user's is in it;
- :mod:`.study` — the study driver behind ``tcscframe study``.
"""
