"""The one exception hierarchy of tcscframe.

Every error that a user can cause (bad YAML, unknown plugin, infeasible design) derives from
:class:`TcscframeError`; the CLI prints it as one line and exits with its ``exit_code``. Any
other exception reaching the CLI is a bug and keeps its traceback (the tox ``HandledError``
pattern).
"""

from __future__ import annotations

import contextlib
import enum


class ExitCode(enum.IntEnum):
    """The exit statuses of the ``tcscframe`` command, defined once (each error class says
    which one it maps to)."""

    OK = 0
    #: a user error without a more specific code
    ERROR = 1
    #: an internal error (a bug: any exception that is not a tcscframe error), printed with its
    #: traceback; 1 as for any uncaught Python exception
    INTERNAL = 1
    #: an invalid experiment file, plugin name or parameter block (nothing was run)
    CONFIGURATION = 2
    #: the design is infeasible (the record of the attempt is written)
    INFEASIBLE = 3
    #: a numerical computation failed (ill-conditioned data, a non-finite result)
    NUMERICAL = 4


class TcscframeError(Exception):
    """Base class of the errors a user can act on. ``exit_code`` is the CLI's exit status."""

    exit_code = ExitCode.ERROR


class ConfigurationError(TcscframeError, ValueError):
    """An experiment file or a plugin's parameters are invalid.

    Parameters
    ----------
    issues : list of tuple (file, line, path, message)
        One entry per problem found; ``line`` is 1-based or ``None`` when unknown.
    """

    exit_code = ExitCode.CONFIGURATION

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

    exit_code = ExitCode.CONFIGURATION


class ModelError(TcscframeError, ValueError):
    """A plant cannot be built or solved as asked (bad data, power flow divergence...)."""


class ResultError(TcscframeError, ValueError):
    """A ``result.json`` cannot be read back: not JSON, a field missing, misspelt or of the
    wrong type, or written under another version of the result schema."""

    exit_code = ExitCode.CONFIGURATION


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

    exit_code = ExitCode.INFEASIBLE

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


class NumericalError(TcscframeError, ArithmeticError):
    """A numerical computation could not be carried out on the given data (non-finite or
    ill-conditioned matrices, a factorisation that failed): the data is valid as
    configuration but not usable numerically."""

    exit_code = ExitCode.NUMERICAL


class NotApplicableError(ModelError, NotImplementedError):
    """A plugin that does not apply to this input, by design (an analytic lineariser on a plant
    without Jacobians): conformance checks skip the combination instead of failing it."""


class Terminated(KeyboardInterrupt):
    """SIGTERM (what ``timeout``, schedulers and clusters send) raised in the main thread, so
    that it unwinds like Ctrl-C: staging folders are removed, nothing half-written remains.
    A ``KeyboardInterrupt`` so that code which cleans up on Ctrl-C cleans up on SIGTERM too."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(f"terminated by signal {signum}")


@contextlib.contextmanager
def at_operating_point(name: str):
    """Errors raised inside the block name the operating point ``name`` (a plant's power flow
    or equilibrium failing at one point of five): the same exception class, its message
    prefixed with ``operating point 'name':``; an exception whose class cannot be rebuilt from
    a message keeps its own and gets the point as a note."""
    try:
        yield
    except Exception as exc:
        where = f"operating point {name!r}"
        if where in str(exc):
            raise
        renamed = _with_message(exc, f"{where}: {exc}")
        if renamed is None:
            exc.add_note(where)
            raise
        raise renamed from exc


def _with_message(exc: Exception, message: str) -> Exception | None:
    """A copy of ``exc`` whose ``str()`` is ``message`` (None when that cannot be done)."""
    import copy

    if isinstance(exc, TcscframeError):
        renamed = copy.copy(exc)
        renamed.args = (message,)
        return renamed
    try:
        return type(exc)(message)
    except Exception:  # noqa: BLE001 - a constructor that wants more than a message
        return None
