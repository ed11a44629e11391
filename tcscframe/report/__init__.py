"""The human-readable report of a run: document model (Markdown/HTML), its content
section by section, and the figures (eigenvalue maps, Bode comparisons, time series).
"""

from .content import MODE_HEADER, build_report
from .deployment import deployment_section
from .document import (MAP_RANGES, REFERENCE_DAMPING_RATIO, OutputPlan, Report,
                       fmt, inline_html, plan_outputs, write_outputs)
from .figures import (DEFAULT_FREQUENCIES_HZ, ELECTROMECHANICAL_BAND_HZ, eigenvalue_map,
                      frequency_response_comparison, bode_comparison_figure, map_window, save)
from .plots import new_figure, plot_bode, plot_damping_map, plot_eigenvalues, plot_simulation, \
    plot_siting

__all__ = [
    "MODE_HEADER", "build_report", "deployment_section", "Report", "fmt", "inline_html",
    "OutputPlan", "plan_outputs", "write_outputs", "MAP_RANGES", "REFERENCE_DAMPING_RATIO",
    "DEFAULT_FREQUENCIES_HZ", "ELECTROMECHANICAL_BAND_HZ", "eigenvalue_map",
    "frequency_response_comparison", "bode_comparison_figure", "map_window", "save",
    "new_figure", "plot_bode", "plot_damping_map", "plot_eigenvalues", "plot_simulation",
    "plot_siting",
]
