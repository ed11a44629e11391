"""Built-in tcscframe plugin package (tcscframe_reduction): controller order reducers.

``balanced-truncation`` and ``residualisation`` (SciPy), ``frequency-limited`` and
``closed-loop-weighted`` (loop-aware), ``slicot-balanced-truncation`` (optional, GPL-2.0 via
slycot). See ``docs/reduction.md``.
"""
