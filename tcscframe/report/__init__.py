"""The human-readable report of a run: document model (Markdown/HTML), its content
section by section, and the figures (eigenvalue maps, Bode comparisons, time series, damping
maps). It reads a finished record and imports nothing of the run or of studies (the writer
that calls it is :mod:`tcscframe.run.outputs`).
"""

from .content import MODE_HEADER, build_report, map_section
from .deployment import deployment_section
from .document import MAP_RANGES, REFERENCE_DAMPING_RATIO, Report, fmt, inline_html
from .figures import (DEFAULT_FREQUENCIES_HZ, ELECTROMECHANICAL_BAND_HZ, eigenvalue_map,
                      frequency_response_comparison, bode_comparison_figure, map_figure, map_window,
                      save)
from .plots import new_figure, plot_bode, plot_damping_map, plot_eigenvalues, plot_simulation, \
    plot_siting

__all__ = [
    "MODE_HEADER", "build_report", "map_section", "deployment_section", "Report", "fmt",
    "inline_html", "MAP_RANGES", "REFERENCE_DAMPING_RATIO",
    "DEFAULT_FREQUENCIES_HZ", "ELECTROMECHANICAL_BAND_HZ", "eigenvalue_map",
    "frequency_response_comparison", "bode_comparison_figure", "map_figure", "map_window",
    "save",
    "new_figure", "plot_bode", "plot_damping_map", "plot_eigenvalues", "plot_simulation",
    "plot_siting",
]
