"""Every extension point of tcscframe, as pluggy hook specifications.

A plugin module implements any of these hooks with ``@tcscframe.hookimpl``; each hook body is
one line returning plugin *classes* (never instances), e.g.::

    @hookimpl
    def tcsc_register_reducers():
        return [BalancedTruncation, Residualisation]

Plugin modules are found through the entry-point group ``tcscframe`` (see
:mod:`tcscframe.registry`). A misspelt hook name (``tcsc_register_synthesizers``) is an error,
caught by ``check_pending``. Each returned class must subclass the interface named in the hook's
docstring and carry a unique ``name`` within its kind.
"""

from __future__ import annotations

import pluggy

PROJECT_NAME = "tcscframe"

hookspec = pluggy.HookspecMarker(PROJECT_NAME)
hookimpl = pluggy.HookimplMarker(PROJECT_NAME)


# ---------------------------------------------------------------------------- models ------
@hookspec
def tcsc_register_plants():
    """Register nonlinear plant models.

    Returns
    -------
    list of type[tcscframe.interfaces.Plant]
    """


@hookspec
def tcsc_register_linearisers():
    """Register linearisers (plant + equilibrium -> linear model).

    Returns
    -------
    list of type[tcscframe.interfaces.Lineariser]
    """


@hookspec
def tcsc_register_uncertainty_sets():
    """Register uncertainty sets (collections of linear models: vertices, samples, membership).

    Returns
    -------
    list of type[tcscframe.interfaces.UncertaintySet]
    """


# ------------------------------------------------------------------------- design ---------
@hookspec
def tcsc_register_synthesisers():
    """Register controller synthesisers (uncertainty set + specification -> DesignResult).

    Returns
    -------
    list of type[tcscframe.interfaces.Synthesiser]
    """


@hookspec
def tcsc_register_solver_backends():
    """Register SDP/QP solver backends that synthesisers and verification call.

    Returns
    -------
    list of type[tcscframe.interfaces.SolverBackend]
    """


@hookspec
def tcsc_register_reducers():
    """Register controller order reducers (controller + order -> ReductionResult).

    Returns
    -------
    list of type[tcscframe.interfaces.Reducer]
    """


# ------------------------------------------------------------------------- validation -----
@hookspec
def tcsc_register_simulators():
    """Register nonlinear time-domain simulators.

    Returns
    -------
    list of type[tcscframe.interfaces.Simulator]
    """


#: hook name -> interface kind (keys of ``tcscframe.interfaces.PLUGIN_KINDS``).
HOOK_KINDS = {
    "tcsc_register_plants": "plant",
    "tcsc_register_linearisers": "lineariser",
    "tcsc_register_uncertainty_sets": "uncertainty set",
    "tcsc_register_synthesisers": "synthesiser",
    "tcsc_register_solver_backends": "solver backend",
    "tcsc_register_reducers": "reducer",
    "tcsc_register_simulators": "simulator",
}
