"""Analysis of linear models and controllers: certificates, modes, identification.

- :mod:`~tcscframe.analysis.verification`: the D-stability verification of a fixed controller on
  a polytope (which certificate to run, per-point eigenvalues);
- :mod:`~tcscframe.analysis.certificates`: the quadratic and the vertex-dependent (extended,
  Finsler) tests, with their one scaling, best-margin solve and verdict rule, and the bisection
  of the certified damping ratio;
- :mod:`~tcscframe.analysis.modal`: eigenvalues, mode shapes, participation factors and the
  electromechanical mode table;
- :mod:`~tcscframe.analysis.identification`: modes identified from time series (matrix
  pencil), envelope decay and settling time;
- :mod:`~tcscframe.analysis.diagnosis`: the pre-flight diagnosis of a design (PBH measures of
  the modes outside each stage's region, the stage-1 damping they allow, blocking modes, the
  removal of the reference-angle mode);
- :mod:`~tcscframe.analysis.modal_lmi`: the verification LMI in closed-loop modal coordinates
  with a structured Lyapunov matrix (the certificate at the scale of real grids);
- :mod:`~tcscframe.analysis.siting`: candidate actuators and signals ranked by geometric modal
  controllability, observability and residue of the target modes, worst case over the
  operating points, and a small set of sites reaching every target mode.
- :mod:`~tcscframe.analysis.deployability`: whether a controller could be installed as it is
  (washout / DC gain, stability of the controller, peak gain over the electromechanical band).
"""

from .certificates import (CONDITIONS, VERTEX_DEPENDENT, QUADRATIC, region_characteristics,
                           extended_region_block, closed_loop_matrices, named_matrices,
                           check_matrices, solve_best_margin, solve_note, lmi_certificate,
                           best_margin_note,
                           AnalysisOptions, vertex_dependent_certificate, quadratic_certificate,
                           verify_vertex_dependent, verify_quadratic, verify_less_conservative,
                           Bisection, bisect_damping, max_certified_damping, certified_damping)
from .identification import (ModalFit, DominantMode, EnvelopeDecay, matrix_pencil, dominant_mode,
                             multichannel_matrix_pencil, oscillation_envelope_decay,
                             settling_time)
from .modal import (ModalAnalysis, modal_analysis, ModeRecord, classify_mode,
                    electromechanical_modes, mode_records, oscillatory_modes)
from .verification import (DENSE_FALLBACK_ORDER, DENSE_FIRST_ORDER, exact_single_model,
                           quadratic_d_stability, verify)
from .diagnosis import (ModeDiagnosis, PreflightReport, ReferenceModeRemoval,
                        STRUCTURAL_TOLERANCE, diagnose, modal_measures, remove_reference_mode)
from .rigid_body import (RigidBodyModes, named_rigid_body_states, rigid_body_mask,
                         rigid_body_modes, rigid_body_modes_of)
from .targets import (EngineerSpecification, ModeInfo, ModeSelector, ModeTarget, ModeVerdict,
                      SpecificationCheck, check_specification, classify_modes,
                      modal_shares, mode_requirement)
from .deployability import DeployabilityCheck, WASHOUT_TOLERANCE, check_deployability
from .modal_lmi import ModalBasis, critical_groups, modal_certificate, real_modal_basis
from .siting import (SiteMeasure, SitingResult, TargetMode, modal_site_measures, propose_sites,
                     rank_sites, target_modes)

__all__ = [
    "DeployabilityCheck", "WASHOUT_TOLERANCE", "check_deployability",
    "CONDITIONS", "VERTEX_DEPENDENT", "QUADRATIC", "region_characteristics",
    "extended_region_block", "closed_loop_matrices", "named_matrices", "check_matrices",
    "solve_best_margin", "solve_note", "lmi_certificate", "best_margin_note", "AnalysisOptions",
    "vertex_dependent_certificate", "quadratic_certificate", "verify_vertex_dependent",
    "verify_quadratic", "verify_less_conservative", "Bisection", "bisect_damping",
    "max_certified_damping", "certified_damping", "ModalFit", "DominantMode", "EnvelopeDecay",
    "matrix_pencil", "multichannel_matrix_pencil", "dominant_mode",
    "oscillation_envelope_decay", "settling_time",
    "ModalAnalysis", "modal_analysis", "ModeRecord", "classify_mode",
    "electromechanical_modes", "mode_records", "oscillatory_modes", "quadratic_d_stability",
    "verify", "DENSE_FALLBACK_ORDER",
    "DENSE_FIRST_ORDER", "exact_single_model", "ModeDiagnosis",
    "PreflightReport", "ReferenceModeRemoval", "STRUCTURAL_TOLERANCE", "diagnose",
    "modal_measures", "remove_reference_mode", "ModalBasis", "critical_groups",
    "modal_certificate", "real_modal_basis", "RigidBodyModes", "named_rigid_body_states",
    "rigid_body_mask", "rigid_body_modes", "rigid_body_modes_of", "EngineerSpecification", "ModeInfo", "ModeSelector", "ModeTarget",
    "ModeVerdict", "SpecificationCheck", "check_specification", "classify_modes",
    "modal_shares", "mode_requirement",
    "SiteMeasure", "SitingResult", "TargetMode", "modal_site_measures", "propose_sites",
    "rank_sites", "target_modes",
]
