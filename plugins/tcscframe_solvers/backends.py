"""SDP solver backends: ``ipm``, Clarabel, SCS, CVXOPT, SDPA and MOSEK, one adapter each.

Every backend implements the one contract, :meth:`solve` of a
:class:`tcscframe.lmi.cone.ConeProgram` into a :class:`tcscframe.lmi.cone.ConeSolution`
(an :class:`tcscframe.lmi.LmiProblem` reaches it through
:meth:`~tcscframe.interfaces.SolverBackend.solve_lmi`, which builds the program): ``ipm``
natively (:mod:`.ipm_front`), Clarabel and SCS through their native Python interfaces
(:mod:`.native`), CVXOPT and SDPA through theirs (:mod:`.direct`: one sparse matrix per unknown,
the data their Schur-complement algorithms exploit, Fujisawa, Kojima & Nakata 1997 for SDPA;
Vandenberghe 2010 for CVXOPT, with this project's structured ``kktsolver`` on LMI programs),
MOSEK through cvxpy (:mod:`.cvxpy_adapter`). A ``cvxpy.Problem`` is solved by any of them with
:func:`.cvxpy_adapter.solve_cvxpy`.

Statuses are mapped onto :class:`tcscframe.types.SolverStatus` by :mod:`.statuses` and
nowhere else. Every solve limits the BLAS threads (:func:`.limits.blas_limit`, threadpoolctl)
after importing its solver.

``auto_priority`` (lower is preferred) follows ``benchmarks/bench_synthesis.py`` on the 23-state,
5-vertex stand-in: CVXOPT with the structured (Kronecker Schur complement) KKT solver was
fastest (38 s for both stages on a loaded machine, against 230-420 s for SDPA through its direct
sparse path), then MOSEK when licensed (not measured here), SDPA, then Clarabel (more than
5 minutes at 23 states, inaccurate on large PSD blocks); SCS is never chosen automatically
(first order, it stops at points that violate the LMIs on these problems).
"""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import Field

from tcscframe.interfaces import SolverBackend, StrictParameters

from .cvxpy_adapter import solve_via_cvxpy
from .direct import solve_cvxopt_direct, solve_sdpa_direct
from .ipm import IpmOptions
from .ipm_front import solve_cone_program
from .limits import blas_limit
from .native import solve_clarabel, solve_scs


class CvxpyBackend(SolverBackend):
    """Base class of the backends other than ``ipm``: options and BLAS threads; the
    default :meth:`solve` poses the program in cvxpy and calls the solver by
    ``cvxpy_name`` (:func:`.cvxpy_adapter.solve_via_cvxpy`); a backend with a native adapter
    overrides it."""

    cvxpy_name: ClassVar[str] = ""
    #: The solver's own option for ``max_wall_time`` (seconds), if it has one.
    wall_time_option: ClassVar[str | None] = None
    cones = frozenset({"lp", "soc", "psd"})
    auto_priority: ClassVar[int | None] = None

    def cvxpy_options(self) -> dict:
        """The solver's own options, from the validated parameters."""
        options = self.parameters.model_dump(
            exclude={"structured", "kkt", "refinement", "retry_refinement", "blas_threads",
                     "max_wall_time", "progress_interval", "early_termination"})
        limit = getattr(self.parameters, "max_wall_time", None)
        if limit is not None and self.wall_time_option:
            options[self.wall_time_option] = limit
        return options

    @property
    def blas_thread_count(self):
        return getattr(self.parameters, "blas_threads", 1)

    def solve(self, program, *, verbose: bool = False):
        return solve_via_cvxpy(program, self.cvxpy_name, self.cvxpy_options(),
                               self.blas_thread_count, verbose, self.requires)


# --------------------------------------------------------------------------------------------
class ClarabelParameters(StrictParameters):
    max_iter: int = Field(200, gt=0, description="interior-point iteration limit")
    tol_gap_abs: float = Field(1e-8, gt=0)
    tol_gap_rel: float = Field(1e-8, gt=0)
    tol_feas: float = Field(1e-8, gt=0)
    max_wall_time: float | None = Field(None, gt=0, description="seconds; the solve is "
                                        "stopped and reported as at its iteration limit")
    # Clarabel's faer LDL runs on a rayon thread pool when it may use several threads: a
    # process forked after the pool exists (a study's combinations and the verify stage's
    # workers are forked) waits for ever on pool threads that fork did not copy. One thread
    # is as fast here (2 cores, BLAS limited to one thread per solve) and never needs the pool.
    max_threads: int = Field(1, ge=1, description="threads of the KKT factorisation; above 1 a "
                             "thread pool that a forked worker (studies, verification) cannot "
                             "use: it hangs")
    direct_solve_method: Literal["qdldl", "faer", "auto"] = Field(
        "auto", description="KKT factorisation (Clarabel's choice by default)")


class ClarabelBackend(CvxpyBackend):
    """Clarabel (Apache-2.0), interior point on a KKT system with dense PSD scalings; its
    native interface (:func:`.native.solve_clarabel`)."""

    name = "clarabel"
    cvxpy_name = "CLARABEL"
    wall_time_option = "time_limit"
    Parameters = ClarabelParameters
    requires = ("clarabel",)
    auto_priority = 30
    iteration_limit_parameter = "max_iter"
    summary = "Clarabel interior-point conic solver (Apache-2.0), native interface"

    def solve(self, program, *, verbose: bool = False):
        return solve_clarabel(program, self.cvxpy_options(), self.blas_thread_count, verbose)


class ScsParameters(StrictParameters):
    # Tight by default: at 1e-6 SCS stopped at points whose certificate failed the eigenvalue
    # check on the analytic test family; at 1e-8 it certified (6 s for both stages there).
    max_iters: int = Field(100000, gt=0)
    eps_abs: float = Field(1e-8, gt=0)
    eps_rel: float = Field(1e-8, gt=0)
    max_wall_time: float | None = Field(None, gt=0, description="seconds; the solve is "
                                        "stopped and reported as at its iteration limit")


class ScsBackend(CvxpyBackend):
    """SCS (MIT), first-order operator splitting; never chosen by ``auto``."""

    name = "scs"
    cvxpy_name = "SCS"
    wall_time_option = "time_limit_secs"
    Parameters = ScsParameters
    requires = ("scs",)
    auto_priority = None
    iteration_limit_parameter = "max_iters"
    accuracy = 1e-3  # first order: ~1e-4 relative on SDPs
    summary = "SCS first-order conic solver (MIT), native interface; low accuracy on LMIs"

    def solve(self, program, *, verbose: bool = False):
        return solve_scs(program, self.cvxpy_options(), self.blas_thread_count, verbose)


class CvxoptParameters(StrictParameters):
    # 1e-5 rather than CVXOPT's 1e-7: at the defaults it ended with "singular KKT matrix"
    # after converging on the early 10-state stand-in; the certificate is checked anyway.
    abstol: float = Field(1e-5, gt=0)
    reltol: float = Field(1e-5, gt=0)
    feastol: float = Field(1e-6, gt=0)
    max_iters: int = Field(100, gt=0)
    kkt: Literal["structured", "default"] = Field(
        "structured", description="KKT solver for LMI programs: Kronecker Schur complement "
        "from the factored LMI terms, or CVXOPT's own")
    # 2 then 4: with feasibility problems (dstab-lmi's default) 2 steps always sufficed and
    # cost 20-25 % less time than 4; with objectives (trace, bounded gains) 2 steps sometimes
    # ended in a solver error where 4 converged, so such a solve is repeated with 4
    refinement: int = Field(2, ge=0, description="iterative refinement steps of the "
                            "structured KKT solver")
    retry_refinement: int | None = Field(
        4, ge=0, description="refinement steps of a second solve when the first ends in a "
        "solver error or short of its tolerances (None: no second solve)")
    blas_threads: int | None = Field(1, gt=0, description="BLAS threads while solving "
                                     "(threadpoolctl; None: leave as is)")
    max_wall_time: float | None = Field(None, gt=0, description="seconds; the solve is "
                                        "stopped and reported as at its iteration limit")
    progress_interval: float | None = Field(10.0, gt=0, description="seconds between "
                                            "progress lines on stderr (direct path)")


class CvxoptBackend(CvxpyBackend):
    """CVXOPT (GPL-3.0) primal-dual interior point with Nesterov-Todd scaling."""

    name = "cvxopt"
    cvxpy_name = "CVXOPT"
    Parameters = CvxoptParameters
    requires = ("cvxopt",)
    licence_note = "GPL-3.0 via cvxopt"
    auto_priority = 10
    iteration_limit_parameter = "max_iters"
    summary = "CVXOPT interior-point conic solver (GPL-3.0), native conelp"

    def solve(self, program, *, verbose: bool = False):
        import cvxopt  # noqa: F401 - its BLAS loaded before the limit is entered

        options = dict(self.cvxpy_options(), kkt=self.parameters.kkt,
                       refinement=self.parameters.refinement,
                       retry_refinement=self.parameters.retry_refinement,
                       blas_threads=self.parameters.blas_threads,
                       max_wall_time=self.parameters.max_wall_time,
                       progress_interval=self.parameters.progress_interval)
        return solve_cvxopt_direct(program, options, verbose)


class SdpaParameters(StrictParameters):
    # Looser than SDPA's 1e-7 and a larger initial point than its 100: on the balanced design
    # LMIs the defaults ended "dFEAS" (primal not converged) where these reached "pdOPT".
    maxIteration: int = Field(100, gt=0)
    epsilonStar: float = Field(1e-5, gt=0, description="relative duality gap tolerance")
    epsilonDash: float = Field(1e-5, gt=0, description="feasibility tolerance")
    lambdaStar: float = Field(1e4, gt=0, description="initial point scale")
    # One thread by default: the machines this runs on are shared and SDPA's own threading
    # did not pay on the problem sizes of the benchmark.
    numThreads: int = Field(1, gt=0)
    blas_threads: int | None = Field(1, gt=0, description="BLAS threads while solving "
                                     "(threadpoolctl; None: leave as is)")
    max_wall_time: float | None = Field(None, gt=0, description="seconds; the solve is "
                                        "stopped and reported as at its iteration limit; direct "
                                        "path, in a forked process")


class SdpaBackend(CvxpyBackend):
    """SDPA (``sdpa-python``, GPL-2.0), primal-dual interior point exploiting sparsity in the
    Schur complement (Fujisawa, Kojima & Nakata 1997)."""

    name = "sdpa"
    cvxpy_name = "SDPA"
    Parameters = SdpaParameters
    requires = ("sdpap",)
    licence_note = "GPL-2.0 via sdpa-python"
    auto_priority = 20
    iteration_limit_parameter = "maxIteration"
    summary = "SDPA interior-point SDP solver (GPL-2.0), native sparse interface"
    cones = frozenset({"lp", "psd"})
    known_failures = {"cone_program_certificates": "SDPA 7 answers the unbounded LP min -x1 "
                      "s.t. x1 = x2, x2 >= 0 with phase pdINF (primal and dual infeasible), "
                      "which certifies neither: reported solver_error, no ray"}

    def solve(self, program, *, verbose: bool = False):
        import sdpap  # noqa: F401 - its BLAS loaded before the limit is entered

        options = dict(self.cvxpy_options(), blas_threads=self.parameters.blas_threads,
                       max_wall_time=self.parameters.max_wall_time)
        return solve_sdpa_direct(program, options, verbose)


class MosekParameters(StrictParameters):
    mosek_params: dict[str, float | int | str] = Field(default_factory=dict,
                                                       description="MOSEK parameters by name")
    max_wall_time: float | None = Field(None, gt=0, description="seconds; the solve is "
                                        "stopped and reported as at its iteration limit")


class MosekBackend(CvxpyBackend):
    """MOSEK (commercial; needs a licence), via cvxpy."""

    name = "mosek"
    cvxpy_name = "MOSEK"
    Parameters = MosekParameters
    requires = ("mosek",)
    licence_note = "commercial, needs a MOSEK licence"
    auto_priority = 15
    summary = "MOSEK interior-point conic solver (licence required) via cvxpy"
    known_failures = {"cone_program_certificates": "through cvxpy an unbounded answer "
                      "carries no ray (cvxpy leaves the variables empty), so it cannot be "
                      "checked"}

    def cvxpy_options(self) -> dict:
        params = dict(self.parameters.mosek_params)
        if self.parameters.max_wall_time is not None:
            params.setdefault("MSK_DPAR_OPTIMIZER_MAX_TIME", self.parameters.max_wall_time)
        return {"mosek_params": params} if params else {}


#: ``ipm``'s default gap target (abstol and reltol) for programs without LMI structure, and
#: for LMI programs (:class:`IpmParameters`).
GAP_TOLERANCE = 1e-7
LMI_GAP_TOLERANCE = 1e-5


class IpmParameters(StrictParameters):
    # None: a target of 1e-7 (objective within about 1e-7 relative) for programs without LMI
    # structure (posed in cvxpy or directly), and 1e-5, the cvxopt backend's, for LMI programs
    # (ConeProgram.factored): the design and verification verdicts were measured with it, and
    # at 1e-7 a sharper stage-1 optimum (min trace) left the D-stability stage 2 of the
    # dstab-lmi-alternating conformance case no room (infeasible)
    abstol: float | None = Field(None, gt=0, description="absolute duality gap tolerance "
                                 "(target; None: 1e-7, or 1e-5 for an LMI program)")
    reltol: float | None = Field(None, gt=0, description="relative duality gap tolerance "
                                 "(target; None: 1e-7, or 1e-5 for an LMI program)")
    fallback_abstol: float = Field(1e-5, gt=0, description="absolute gap at which a solve "
                                   "stopped short of the target is still optimal")
    fallback_reltol: float = Field(1e-5, gt=0, description="relative gap at which a solve "
                                   "stopped short of the target is still optimal")
    feastol: float = Field(1e-6, gt=0, description="relative primal and dual residual "
                           "tolerance of an optimal point")
    infeasibility_tolerance: float = Field(
        1e-6, gt=0, description="tolerance of the infeasibility and unboundedness "
        "certificate tests (residual over decrease, docs/ipm-solver.md)")
    max_iterations: int = Field(100, gt=0, description="interior-point iteration limit")
    max_wall_time: float | None = Field(None, gt=0, description="seconds; stop and report "
                                        "the solve as at its iteration limit after that")
    # 2 as on the cvxopt direct path: with 1 the verification LMIs of the paper case stalled
    # one digit short of the gap tolerance (the dual residual lost to the normal equations)
    refinement: int = Field(2, ge=0, description="iterative refinement steps per KKT solve "
                            "(at most)")
    # a pass is skipped once the KKT residual is this small relative to the right-hand side:
    # in the first half of a solve the first solve is already at 1e-14..1e-11 (verification
    # LMIs of the paper case), near the optimum at 1e-6..1e-4 where both passes still run
    refinement_tolerance: float = Field(1e-9, ge=0, description="relative KKT residual "
                                        "below which refinement stops (0: always refine)")
    progress_interval: float | None = Field(10.0, gt=0, description="seconds between "
                                            "progress lines on stderr (None: never)")
    blas_threads: int | None = Field(1, gt=0, description="BLAS threads while solving "
                                     "(threadpoolctl; None: leave as is)")
    early_termination: bool = Field(True, description="stop a problem that declares an "
                                    "acceptance test (certificates, feasibility stages) at the "
                                    "first strictly feasible iterate that passes it")


class IpmBackend(SolverBackend):
    """This project's primal-dual interior-point SDP solver (BSD-3, :mod:`.ipm`): Nesterov-Todd
    direction, Mehrotra predictor-corrector, self-dual embedding, equalities in the KKT
    system, and for LMI programs the structured Schur complement of :mod:`.schur`."""

    name = "ipm"
    Parameters = IpmParameters
    cones = frozenset({"lp", "psd"})
    requires = ()
    auto_priority = 5
    iteration_limit_parameter = "max_iterations"
    summary = "tcscframe's own interior-point SDP solver (BSD-3), structured Schur complement"

    def options(self, verbose: bool = False, lmi: bool = False) -> IpmOptions:
        """The method's options; ``lmi``: for an LMI program (the gap default differs)."""
        p = self.parameters
        default = LMI_GAP_TOLERANCE if lmi else GAP_TOLERANCE
        return IpmOptions(abstol=default if p.abstol is None else p.abstol,
                          reltol=default if p.reltol is None else p.reltol,
                          feastol=p.feastol,
                          fallback_abstol=p.fallback_abstol,
                          fallback_reltol=p.fallback_reltol,
                          infeasibility_tolerance=p.infeasibility_tolerance,
                          max_iterations=p.max_iterations, max_wall_time=p.max_wall_time,
                          refinement=p.refinement,
                          refinement_tolerance=p.refinement_tolerance, verbose=verbose,
                          progress_interval=p.progress_interval,
                          early_termination=p.early_termination)

    def solve(self, program, *, verbose: bool = False):
        """The structured path for an LMI program, the dense one otherwise
        (:func:`.ipm_front.solve_cone_program`); the point comes back whatever the status,
        unless the status proves the program empty (then the certificate does)."""
        with blas_limit(self.parameters.blas_threads):
            return solve_cone_program(program, self.options(verbose,
                                                             program.factored is not None))


BACKENDS = [IpmBackend, SdpaBackend, CvxoptBackend, MosekBackend, ClarabelBackend,
            ScsBackend]
