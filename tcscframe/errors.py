"""The one exception hierarchy of tcscframe.

Every error that a user can cause (bad YAML, unknown plugin, infeasible design) derives from
:class:`TcscframeError`; the CLI prints it as one line and exits with its ``exit_code``. Any
other exception reaching the CLI is a bug and keeps its traceback (the tox ``HandledError``
pattern).
"""

from __future__ import annotations


class TcscframeError(Exception):
    """Base class of the errors a user can act on. ``exit_code`` is the CLI's exit status."""

    exit_code = 1


class ConfigurationError(TcscframeError, ValueError):
    """An experiment file or a plugin's parameters are invalid.

    Parameters
    ----------
    issues : list of tuple (file, line, path, message)
        One entry per problem found; ``line`` is 1-based or ``None`` when unknown.
    """

    exit_code = 2

    def __init__(self, issues):
        self.issues = list(issues)
        super().__init__("\n".join(self.format_lines()))

    def format_lines(self):
        lines = []
        for file, line, path, message in self.issues:
            location = f"{file}:{line}" if line is not None else f"{file}"
            lines.append(f"{location}: {path}: {message}" if path else f"{location}: {message}")
        return lines


class PluginError(TcscframeError, LookupError):
    """A plugin is unknown, broken or registered twice."""

    exit_code = 2


class ModelError(TcscframeError, ValueError):
    """A plant cannot be built or solved as asked (bad data, power flow divergence...)."""


class InfeasibleError(TcscframeError):
    """An LMI problem is infeasible or was not solved accurately.

    Parameters
    ----------
    message : str
        What failed, for a human.
    stage : str
        Which stage of a design failed (``"stage-1"``, ``"verification"``...).
    status : str
        The shared solver status (see :class:`tcscframe.types.SolverStatus`).
    report : object, optional
        The structured report of the failure (a ``DesignResult`` or ``SolveReport``).
    """

    exit_code = 3

    def __init__(self, message, *, stage="", status="", report=None):
        self.stage = stage
        self.status = status
        self.report = report
        super().__init__(message)


class SolverUnavailableError(PluginError):
    """A solver backend was asked for by name but is not installed."""


class ReductionError(TcscframeError, ValueError):
    """A reduction cannot be carried out (order out of range, imaginary-axis poles...)."""


class IdentificationError(TcscframeError, ValueError):
    """A signal cannot be analysed as asked (non-uniform or too few samples, no oscillation)."""
