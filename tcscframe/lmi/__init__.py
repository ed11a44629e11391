"""Linear matrix inequalities: affine matrix expressions, problems, and LMI regions.

- :mod:`~tcscframe.lmi.problem`: affine expressions in matrix unknowns (:class:`Affine`),
  :class:`LmiProblem` and :func:`solve_lmi` (through a registered solver backend);
- :mod:`~tcscframe.lmi.cone`: the contract of every solver backend, :class:`ConeProgram`
  (which :meth:`LmiProblem.cone_program` produces) in, :class:`ConeSolution` out;
- :mod:`~tcscframe.lmi.regions`: the D-stability blocks of Chilali & Gahinet (IEEE TAC 1996):
  damping sector, decay strip, disk; certificate margins checked by eigenvalues, and the one
  certificate rule (:func:`certificate_check`), which ignores the solver's status.
"""

from .cone import (ConeCertificate, ConeDimensions, ConeProgram, ConeSolution, FactoredBlock,
                   FactoredForm, MatrixUnknown, cone_min_eigenvalue, cone_to_vec,
                   finished_solution, project, smat, svec, svec_to_vec)
from .problem import (Affine, is_affine, bmat, LmiBlock, LmiProblem, scalar_times, LmiSolution,
                      solve_lmi, max_eigenvalue, symmetrise)
from .regions import (sector_block, strip_block, disk_block, region_blocks, block_margins,
                      CERTIFICATE_TOLERANCE, CertificateCheck, certificate_check, certified,
                      region_certificate_margins, condition_number)

__all__ = [
    "Affine", "is_affine", "bmat", "LmiBlock", "LmiProblem", "scalar_times", "LmiSolution",
    "ConeCertificate", "ConeDimensions", "ConeProgram", "ConeSolution", "FactoredBlock",
    "FactoredForm", "MatrixUnknown", "cone_min_eigenvalue", "cone_to_vec", "finished_solution",
    "project", "svec", "smat", "svec_to_vec", "solve_lmi", "max_eigenvalue", "symmetrise", "sector_block",
    "strip_block", "disk_block",
    "region_blocks", "block_margins", "CERTIFICATE_TOLERANCE", "CertificateCheck",
    "certificate_check", "certified",
    "region_certificate_margins", "condition_number",
]
