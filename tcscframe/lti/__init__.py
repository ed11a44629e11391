"""Linear time-invariant building blocks shared by every stage and plugin.

- :mod:`~tcscframe.lti.loops`: the closed loop of a plant and a controller (positive feedback
  ``u = K y``, signals matched by name);
- :mod:`~tcscframe.lti.polytope`: convex combinations and the vertex polytope uncertainty set;
- :mod:`~tcscframe.lti.norms`: frequency responses and H-infinity norms;
- :mod:`~tcscframe.lti.transfer`: zeros, poles and gain of a SISO model and its factored
  transfer function;
- :mod:`~tcscframe.lti.leadlag`, :mod:`~tcscframe.lti.pss_formats`: a SISO controller as
  washout and lead-lag blocks (exact or fitted), as PST ``pss_con`` and IEEEST parameters;
- :mod:`~tcscframe.lti.channels`: a decentralised controller split into its devices
  independent SISO channels;
- :mod:`~tcscframe.lti.discrete`: the discrete-time controller (Tustin, prewarped);
- :mod:`~tcscframe.lti.scaling`: one common state balancing of a family of models (or of
  state matrices), used by every LMI design and analysis.
"""

from .loops import closed_loop, closed_loop_state_matrices
from .norms import frequency_response, transfer_function_at, hinf_norm, difference_norm
from .polytope import (check_common_signals, check_design_models, convex_combination,
                       VertexPolytope)
from .transfer import factored_transfer_function, siso_zpk, time_constant_factors
from .leadlag import (LeadLagChain, NotLeadLag, band_frequencies, fit_pst_structure,
                      leadlag_chain, relative_error, siso_response)
from .pss_formats import (ieeest_parameters, ieeest_response, pss2_parameters, pss2_response,
                          pss_con_row, pst_parameters, pst_response)
from .channels import siso_channels
from .discrete import DiscreteController, comparison_frequencies, discretise, tustin_prewarped
from .scaling import (PolytopeScaling, balance_polytope, scale_models, scale_state_matrices,
                      time_scale)

__all__ = [
    "closed_loop", "closed_loop_state_matrices", "frequency_response", "transfer_function_at", "hinf_norm",
    "difference_norm", "check_common_signals", "check_design_models", "convex_combination",
    "VertexPolytope",
    "PolytopeScaling", "balance_polytope", "scale_models", "scale_state_matrices", "time_scale",
    "factored_transfer_function", "siso_zpk", "time_constant_factors",
    "LeadLagChain", "NotLeadLag", "band_frequencies", "fit_pst_structure", "leadlag_chain",
    "relative_error", "siso_response", "ieeest_parameters", "ieeest_response", "pss_con_row",
    "pss2_parameters", "pss2_response",
    "pst_parameters", "pst_response", "DiscreteController", "comparison_frequencies",
    "discretise", "tustin_prewarped", "siso_channels",
]
