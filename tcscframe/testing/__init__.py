"""Test data and the conformance checks for plugin authors.

- :mod:`~tcscframe.testing.synthetic`: seeded synthetic polytopes with a known structure and an
  LQG reference controller;
- :mod:`~tcscframe.testing.systems`: seeded stable and unstable controllers, small-gain plants,
  and references independent of any reducer (Hankel singular values, DC gain, a dense sweep);
- :mod:`~tcscframe.testing.plants`: unregistered DAE plants with known responses (a linear DAE,
  a nonlinear classical machine with its closed-form linearisation);
- :mod:`~tcscframe.testing.cone_programs`: seeded LP/SDP programs and control LMIs with
  known answers (optimal, infeasible, unbounded) and a numpy-only check of any solver's
  answer (KKT residuals, eigenvalues, Farkas certificates), for differential tests of solvers;
- :mod:`~tcscframe.testing.sdpa`: a strict reader and a writer of the SDPA sparse format
  (``.dat-s``, SDPLIB's), its primal and dual as ``cvxpy`` problems; :mod:`~tcscframe.testing.sdp_library`: seeded SDPs of SDPLIB's
  classes (control, H-infinity, truss, Lovasz theta, max-cut) with references from a second
  method;
- :mod:`~tcscframe.testing.components`: a central-difference check of a grid component's
  analytic Jacobians (:func:`check_block_jacobians`);
- :mod:`~tcscframe.testing.checks`: one check function per property a plugin of a kind must
  have (:data:`CHECKS`, by kind: plants, uncertainty sets, synthesisers, reducers, simulators,
  solver backends), run by ``pytest --pyargs tcscframe.testing`` on every installed plugin, or
  from a plugin's own tests with :func:`parametrize_with_checks` and :func:`run_check`;
  ``known_failures`` declared by a plugin are reported as expected failures, plugins whose
  requirements are missing as skipped.
"""

from . import (backend_checks, common, components, cone_programs, plants, reducer_checks,
               sdp_library, sdpa, simulator_checks, systems)
from .backend_checks import *  # noqa: F401,F403 - each module declares its public names
from .checks import (CHECKS, check_plant_names_and_sizes,
                     check_plant_equilibrium_is_a_rest_point, check_plant_linear_models,
                     check_plant_candidate_signals, check_plant_simulation_starts_at_rest,
                     check_uncertainty_vertices_share_signals,
                     check_uncertainty_samples_are_reproducible_members,
                     check_uncertainty_membership, second_order, easy_polytope, InaccurateBackend,
                     check_synthesiser_designs, check_synthesiser_impossible,
                     check_synthesiser_inaccurate, check_synthesiser_feedthrough, all_checks,
                     run_check, parametrize_with_checks, check_plugin)
from .common import *  # noqa: F401,F403
from .components import *  # noqa: F401,F403
from .cone_programs import *  # noqa: F401,F403
from .plants import *  # noqa: F401,F403
from .reducer_checks import *  # noqa: F401,F403
from .sdp_library import *  # noqa: F401,F403
from .sdpa import *  # noqa: F401,F403
from .simulator_checks import *  # noqa: F401,F403
from .synthetic import lqg_controller, synthetic_polytope
from .systems import *  # noqa: F401,F403

__all__ = [
    "CHECKS", "check_plant_names_and_sizes",
    "check_plant_equilibrium_is_a_rest_point", "check_plant_linear_models",
    "check_plant_candidate_signals", "check_plant_simulation_starts_at_rest",
    "check_uncertainty_vertices_share_signals",
    "check_uncertainty_samples_are_reproducible_members", "check_uncertainty_membership",
    "second_order", "easy_polytope", "InaccurateBackend", "check_synthesiser_designs",
    "check_synthesiser_impossible", "check_synthesiser_inaccurate",
    "check_synthesiser_feedthrough", "all_checks", "run_check", "parametrize_with_checks",
    "check_plugin", "synthetic_polytope", "lqg_controller",
    *common.__all__, *systems.__all__, *plants.__all__, *reducer_checks.__all__,
    *simulator_checks.__all__, *backend_checks.__all__, *cone_programs.__all__,
    *components.__all__, *sdpa.__all__, *sdp_library.__all__,
]
