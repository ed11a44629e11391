"""tcscframe: robust damping-controller design for power systems, built from plugins.

The core defines the interfaces (:mod:`tcscframe.interfaces`), the types that flow between
them (:mod:`tcscframe.types`), the extension points (:mod:`tcscframe.hookspecs`), the plugin
registry (:mod:`tcscframe.registry`), the experiment schema (:mod:`tcscframe.schema`) and the
pipeline (:mod:`tcscframe.pipeline`). Implementations live in plugins.
"""

from .hookspecs import hookimpl
from .types import (Certificate, DesignResult, Equilibrium, Event, LinearModel,
                    OperatingPoint, PointCheck, ReductionResult, SimulationResult, SolveReport,
                    SolverStatus, Specification, StageReport, VerificationResult)

__version__ = "0.1.0"

__all__ = [
    "Certificate", "DesignResult", "Equilibrium", "Event", "LinearModel", "OperatingPoint",
    "PointCheck", "ReductionResult", "SimulationResult", "SolveReport", "SolverStatus",
    "Specification", "StageReport", "VerificationResult", "hookimpl", "__version__",
]
