"""A cvxpy problem solved by a registered solver backend, for the tests of the SDPA reader and
the generated SDP library (the backend contract takes a cone program; the solver plugin's cvxpy
adapter canonicalises the problem to one)."""

from tcscframe.registry import get_registry
from tcscframe_solvers.cvxpy_adapter import solve_cvxpy


def solve_with_backend(problem, backend: str, options=None):
    """Solve ``problem`` in place with the backend ``backend`` (its parameters ``options``);
    returns its :class:`tcscframe.types.SolveReport`."""
    return solve_cvxpy(problem, get_registry().create_backend(backend, options))
