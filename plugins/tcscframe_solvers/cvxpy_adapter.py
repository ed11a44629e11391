"""cvxpy on both sides of the conic contract, as one adapter among others.

- :func:`solve_via_cvxpy`: a :class:`tcscframe.lmi.cone.ConeProgram` posed in cvxpy and handed
  to a solver cvxpy knows by name (MOSEK's adapter; any other cvxpy solver the same way).
- :func:`solve_cvxpy`: the other direction, a ``cvxpy.Problem`` solved by any registered
  backend: cvxpy canonicalises it to the cone program (:class:`ContractSolver`, a cvxpy
  ``ConicSolver``), the backend's :meth:`solve <tcscframe.interfaces.SolverBackend.solve>`
  answers, and cvxpy unpacks the point and the duals into the problem's variables and
  constraints. This is how a problem written in cvxpy (benchmark libraries, tests) reaches
  ``ipm``.

cvxpy's PSD rows are the full column-major ``vec`` of the constrained matrix (not necessarily
symmetric in its coefficients): ``Q^T`` of :func:`tcscframe.lmi.cone.svec_to_vec` maps them to
the ``svec`` of their symmetric part, and ``Q`` maps the dual back.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import scipy.sparse as sp

from tcscframe.lmi.cone import (ConeCertificate, ConeDimensions, ConeProgram, ConeSolution,
                                cone_to_vec, finished_solution, svec)
from tcscframe.types import SolveReport, SolverStatus

from .limits import blas_limit
from .statuses import CVXPY_STATUS, TO_CVXPY_STATUS


# --------------------------------------------------------------------------------------------
# ConeProgram -> cvxpy -> a solver by name
# --------------------------------------------------------------------------------------------
def _cvxpy_constraints(program: ConeProgram, x):
    """``(equalities, orthant, socs, psds)``: the constraints of ``program`` on ``x``."""
    import cvxpy as cp

    dims = program.dims
    slack = program.h - program.G @ x
    equalities = [program.A @ x == program.b] if program.b.size else []
    orthant = [slack[:dims.l] >= 0] if dims.l else []
    soc = dims.soc_offsets
    socs = [cp.SOC(slack[start], slack[start + 1:end]) for start, end in zip(soc[:-1], soc[1:])]
    psds = []
    offsets = dims.psd_offsets
    for i, k in enumerate(dims.s):
        rows = slice(offsets[i], offsets[i + 1])
        full = cone_to_vec(ConeDimensions(s=(k,)))
        matrix = cp.reshape(full @ (program.h[rows] - program.G[rows] @ x), (k, k), order="F")
        psds.append(matrix >> 0)
    return equalities, orthant, socs, psds


def solve_via_cvxpy(program: ConeProgram, solver: str, options: dict, threads, verbose: bool,
                    requires=()) -> ConeSolution:
    """``program`` solved by the cvxpy solver named ``solver`` with ``options``; the duals
    read from cvxpy's constraints (cvxpy's convention: ``y`` of ``A x == b`` enters its
    Lagrangian as ``+ y^T (A x - b)``, the cone duals are in their cones)."""
    import importlib

    import cvxpy as cp

    for module in requires:  # the solver's BLAS loaded before the limit is entered
        importlib.import_module(module)
    start = time.perf_counter()
    x = cp.Variable(program.n, name="x")
    equalities, orthant, socs, psds = _cvxpy_constraints(program, x)
    problem = cp.Problem(cp.Minimize(program.c @ x), equalities + orthant + socs + psds)
    built = time.perf_counter() - start
    start = time.perf_counter()
    try:
        with blas_limit(threads), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # cvxpy's notes on inaccurate solves
            problem.solve(solver=solver, verbose=verbose, **options)
    except (cp.error.SolverError, ValueError, ArithmeticError) as exc:
        return ConeSolution(SolverStatus.SOLVER_ERROR, setup_time_s=built,
                            solve_time_s=time.perf_counter() - start,
                            message=f"{type(exc).__name__}: {exc}")
    elapsed = time.perf_counter() - start
    status = CVXPY_STATUS.get(problem.status, SolverStatus.SOLVER_ERROR)
    stats = problem.solver_stats
    fields = dict(iterations=getattr(stats, "num_iters", None), setup_time_s=built,
                  solve_time_s=elapsed, message=f"cvxpy status {problem.status}")
    point = None if x.value is None else np.asarray(x.value, float).ravel()
    z, y = _duals(program, orthant, socs, psds, equalities)
    if status.proves_emptiness:
        # cvxpy hands a certificate back in the duals (infeasible) or the variables (a ray)
        return finished_solution(program, status,
                                 certificate=_certificate(program, status, point, z, y),
                                 **fields)
    if point is None or z is None:
        z = y = None
    return finished_solution(program, status, point, None, z, y, **fields)


def _duals(program, orthant, socs, psds, equalities):
    """``(z, y)`` from cvxpy's constraints (``None`` when cvxpy gave none)."""
    duals = []
    if orthant:
        duals.append(orthant[0].dual_value)
    for constraint in socs:
        value = constraint.dual_value
        duals.append(None if value is None else np.concatenate([np.ravel(v) for v in value]))
    for constraint in psds:
        value = constraint.dual_value
        duals.append(None if value is None else svec(value))
    y = np.zeros(0)
    if equalities:
        y = equalities[0].dual_value
    if any(d is None for d in duals) or y is None:
        return None, None
    z = np.concatenate([np.asarray(d, float).ravel() for d in duals]) if duals else np.zeros(0)
    y = np.asarray(y, float).ravel()
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(y))):
        return None, None
    return z, y


def _certificate(program, status, point, z, y):
    """The certificate of an infeasible or unbounded answer, normalised (``None`` when cvxpy
    gave none)."""
    if status.value.startswith("infeasible") and z is not None:
        decrease = -(float(program.h @ z) + float(program.b @ y))
        if decrease > 0:
            return ConeCertificate("infeasible", z=z / decrease, y=y / decrease)
    if status.value.startswith("unbounded") and point is not None:
        slope = -float(program.c @ point)
        if slope > 0:
            return ConeCertificate("unbounded", x=point / slope)
    return None


# --------------------------------------------------------------------------------------------
# cvxpy -> ConeProgram -> a registered backend
# --------------------------------------------------------------------------------------------
def contract_solver_class():
    """The cvxpy ``ConicSolver`` class that hands cvxpy's cone program to a backend (built
    on first use: cvxpy is imported lazily)."""
    import cvxpy.settings as s
    from cvxpy.constraints import PSD, SOC, NonNeg, Zero
    from cvxpy.reductions.solvers.conic_solvers.conic_solver import ConicSolver

    class ContractSolver(ConicSolver):
        """``problem.solve(solver=ContractSolver(backend))``: zero, orthant, second-order and
        PSD cones; the backend refuses the cones it lacks with a status."""

        MIP_CAPABLE = False
        SUPPORTED_CONSTRAINTS = ConicSolver.SUPPORTED_CONSTRAINTS + [SOC, PSD]

        def __init__(self, backend):
            super().__init__()
            self.backend = backend
            self.last_solution: ConeSolution | None = None

        def name(self):
            return f"TCSCFRAME_{self.backend.name.upper()}"

        def import_solver(self):
            return None

        def cite(self, data):
            return f"tcscframe solver backend {self.backend.name!r}"

        def apply(self, problem):
            data, inverse = {}, {self.VAR_ID: problem.x.id}
            if not problem.formatted:
                problem = self.format_constraints(problem, None)
            data[s.PARAM_PROB] = problem
            data[self.DIMS] = inverse[self.DIMS] = problem.cone_dims
            constraints = problem.constr_map
            inverse[self.EQ_CONSTR] = constraints[Zero]
            inverse[self.NEQ_CONSTR] = constraints[NonNeg] + constraints[SOC] + \
                constraints[PSD]
            c, offset, A, b = problem.apply_parameters()
            inverse[s.OFFSET] = offset
            equalities = problem.cone_dims.zero
            data[s.C] = np.asarray(c, float)
            data[s.A], data[s.B] = -A[:equalities], b[:equalities]
            data[s.G], data[s.H] = -A[equalities:], b[equalities:]
            return data, inverse

        def solve_via_data(self, data, warm_start, verbose, solver_opts, solver_cache=None):
            cone = data[self.DIMS]
            dims = ConeDimensions(int(cone.nonneg), tuple(int(q) for q in cone.soc),
                                  tuple(int(k) for k in cone.psd))
            full = dims.l + sum(dims.q) + sum(k * k for k in dims.s)
            to_svec = cone_to_vec(dims).T.tocsr()
            G = sp.csr_matrix(data[s.G])
            if G.shape[0] != full:
                raise ValueError(f"cvxpy's cone rows ({G.shape[0]}) are not the full vec "
                                 f"layout ({full})")
            program = ConeProgram(data[s.C], to_svec @ G, to_svec @ np.asarray(data[s.H],
                                                                               float),
                                  dims, sp.csr_matrix(data[s.A]),
                                  np.asarray(data[s.B], float), name="cvxpy problem")
            solution = self.backend.solve(program, verbose=verbose)
            self.last_solution = solution
            out = {"status": TO_CVXPY_STATUS[solution.status]}
            present = out["status"] in s.SOLUTION_PRESENT and solution.x is not None
            if out["status"] in s.SOLUTION_PRESENT and not present:
                # cvxpy unpacks a point for user_limit: without one it must see a failure
                # (solve_cvxpy then reports the solution's own status)
                out["status"] = s.SOLVER_ERROR
            if present:
                z = None if solution.z is None else cone_to_vec(dims) @ solution.z
                out.update({"value": float(program.c @ solution.x), "primal": solution.x,
                            "eq_dual": solution.y, "ineq_dual": z})
            return out

    return ContractSolver


def solve_cvxpy(problem, backend, *, verbose: bool = False) -> SolveReport:
    """Solve a ``cvxpy.Problem`` in place with a registered backend (its variables and
    constraints receive the point and the duals when there is one); the report's status is
    the backend's."""
    import cvxpy as cp

    solver = contract_solver_class()(backend)
    start = time.perf_counter()
    try:
        problem.solve(solver=solver, verbose=verbose)
    except (cp.error.SolverError, ValueError, ArithmeticError) as exc:
        stopped = solver.last_solution  # e.g. an iteration limit, which cvxpy calls a failure
        if isinstance(exc, cp.error.SolverError) and stopped is not None:
            return dataclass_report(stopped, backend.name, time.perf_counter() - start)
        return SolveReport(backend.name, SolverStatus.SOLVER_ERROR,
                           solve_time_s=time.perf_counter() - start,
                           message=f"{type(exc).__name__}: {exc}")
    solution = solver.last_solution
    if solution is None:
        return SolveReport(backend.name, SolverStatus.SOLVER_ERROR,
                           solve_time_s=time.perf_counter() - start,
                           message=f"cvxpy status {problem.status}")
    report = dataclass_report(solution, backend.name, time.perf_counter() - start)
    if report.status.solved and problem.value is not None:  # cvxpy's value has the offset
        report = SolveReport(report.backend, report.status, report.setup_time_s,
                             report.solve_time_s, report.iterations, float(problem.value),
                             report.message)
    return report


def dataclass_report(solution: ConeSolution, backend: str, elapsed: float) -> SolveReport:
    """The report of a solve through cvxpy: cvxpy's own work counted as setup."""
    report = solution.report(backend)
    setup = max(elapsed - report.solve_time_s, 0.0)
    return SolveReport(report.backend, report.status, setup, report.solve_time_s,
                       report.iterations, report.objective, report.message)


__all__ = ["contract_solver_class", "dataclass_report", "solve_cvxpy", "solve_via_cvxpy"]
