"""tcscframe: robust damping-controller design for power systems, built from plugins.

The core defines the interfaces (:mod:`tcscframe.interfaces`), the types that flow between
them (:mod:`tcscframe.types`), the extension points (:mod:`tcscframe.hookspecs`), the plugin
registry (:mod:`tcscframe.registry`), the experiment schema (:mod:`tcscframe.schema`) and the
pipeline (:mod:`tcscframe.pipeline`). Implementations live in plugins.
"""

import os

# Our matrices are small (tens to a few hundred rows): OpenBLAS worker threads buy nothing and,
# on shared 2-core machines, spin against other jobs (measured 10-130x slower SVDs and LMI
# solves). Effective only when numpy is not imported yet; an explicit user setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .hookspecs import hookimpl  # noqa: E402
from .types import (Certificate, DesignResult, Equilibrium, Event,  # noqa: E402
                    LinearModel, OperatingPoint, PointCheck, ReductionResult, SimulationResult, SolveReport,
                    SolverStatus, Specification, StageReport, VerificationResult)

__version__ = "0.1.0"

__all__ = [
    "Certificate", "DesignResult", "Equilibrium", "Event", "LinearModel", "OperatingPoint",
    "PointCheck", "ReductionResult", "SimulationResult", "SolveReport", "SolverStatus",
    "Specification", "StageReport", "VerificationResult", "hookimpl", "__version__",
]
