"""The typed record of a run: the pydantic models ``result.json`` is written from, read back
into and described by (its JSON Schema is :meth:`RunRecord.model_json_schema`).

Every model is frozen and refuses unknown fields, so a misspelt or renamed field fails at
validation, naming the field. Units are in each field's description. Damping ratios are
dimensionless fractions (``0.05`` is 5 %), frequencies of modes Hz, real and imaginary parts of
eigenvalues 1/s and rad/s, times s. What a plugin alone defines (equilibrium diagnostics,
solver diagnostics, plant parameters) stays a JSON object: the framework states its own
fields, not a plugin's.

Optional sections a run did not produce are left out of ``result.json`` (not written as
``null``), as they always were; reading a file back fills them with ``None``.

The record is versioned by :data:`RESULT_SCHEMA_VERSION`: a field may be added without a new
version, a field removed or changed in meaning only with one.
"""

from .base import RESULT_SCHEMA_VERSION, Number, PluginObject, RecordModel
from .deployment import (Deployability, Deployment, Discretisation, LeadLag, LeadLagChain,
                         LeadLagForm, LeadLagStage, SecondOrderSection)
from .design import (Certificate, Design, GivenDesign, LostMode, OrderCandidate, OrderSelection,
                     Reduction, SpecificationRecord, Stage, SynthesisedDesign)
from .maps import FailedPoint, MapAxis, MapVertex, MapWorst, RobustnessMap
from .plant import ClosedLoop, DesignModel, Loop, Mode, OperatingPointRecord, UncertaintyRecord
from .run import PluginVersion, RunRecord, Software, result_schema
from .simulation import (DominantMode, InputEffort, OutputResponse, RingDownComparison,
                         RingDownMode, RingDownPair, Simulation, SimulationEvent, SimulationRun)
from .siting import Site, SiteMeasure, Siting, TargetMode
from .verification import (ClassVerdict, ControllerCheck, EngineerSpecification, ModeVerdict,
                           PeakGain, ValidationModel, Verification, VertexCheck)

__all__ = ["RESULT_SCHEMA_VERSION", "Certificate", "ClassVerdict", "ClosedLoop",
           "ControllerCheck", "Deployability", "Deployment", "Design", "DesignModel",
           "Discretisation", "DominantMode", "EngineerSpecification", "FailedPoint",
           "GivenDesign", "InputEffort", "LeadLag", "LeadLagChain", "LeadLagForm", "LeadLagStage",
           "Loop", "LostMode", "MapAxis", "MapVertex", "MapWorst", "Mode", "ModeVerdict", "Number",
           "OperatingPointRecord", "OrderCandidate", "OrderSelection", "OutputResponse", "PeakGain", "PluginObject", "PluginVersion",
           "RecordModel", "Reduction", "RingDownComparison", "RingDownMode", "RingDownPair", "RobustnessMap", "RunRecord", "SecondOrderSection",
           "Simulation", "SimulationEvent", "SimulationRun", "Site", "SiteMeasure", "Siting",
           "Software", "SpecificationRecord", "Stage", "SynthesisedDesign", "TargetMode",
           "UncertaintyRecord", "ValidationModel", "Verification", "VertexCheck",
           "result_schema"]
