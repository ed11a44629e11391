"""The LMI regions of Chilali & Gahinet (1996) and the eigenvalue check of a certificate.

Conic sector, vertical strip and disk, written for an expression ``N`` that stands for either
``M X`` (Lyapunov matrix on the right) or ``P M`` (on the left). The functions work on numpy
arrays and on :class:`tcscframe.lmi.problem.Affine` alike, so the very same code builds the
constraints and checks the certificate afterwards (:func:`block_margins`, :func:`certified`).

References
----------
M. Chilali, P. Gahinet, "H-infinity design with pole placement constraints: an LMI approach",
IEEE Trans. Automatic Control 41(3), 1996.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .problem import bmat, max_eigenvalue, symmetrise


def sector_block(N, min_damping_ratio: float):
    """Conic sector ``zeta >= zeta_0`` for ``N = M X`` (or ``N = P M``).

    ``[[sin(theta) (N + N^T), cos(theta) (N - N^T)], [cos(theta) (N^T - N), sin(theta)
    (N + N^T)]] < 0`` with ``theta = arccos(zeta_0)``: the eigenvalues of ``M`` have damping
    ratio above ``zeta_0`` iff a positive definite ``X`` (or ``P``) makes it hold. The 2n x 2n
    real block is the image of the n x n complex Hermitian ``e^{-j phi} N + e^{j phi} N^T``
    (``phi = pi/2 - theta``); solvers here take real cones only, so the real form is built.
    """
    theta = float(np.arccos(min_damping_ratio))
    s, c = np.sin(theta), np.cos(theta)
    Nt = N.T
    symmetric = (N + Nt) * s
    skew = (N - Nt) * c
    return bmat([[symmetric, skew], [-skew, symmetric]])


def strip_block(N, lyapunov, min_decay_rate: float):
    """Half-plane ``Re(s) <= -alpha``: ``N + N^T + 2 alpha X < 0``."""
    return N + N.T + lyapunov * (2.0 * float(min_decay_rate))


def disk_block(N, lyapunov, radius: float):
    """Disk ``|s| <= r`` centred at the origin: ``[[-r X, N], [N^T, -r X]] < 0``."""
    scaled = lyapunov * (-float(radius))
    return bmat([[scaled, N], [N.T, scaled]])


def region_blocks(N, lyapunov, min_damping_ratio: float, min_decay_rate: float | None = None,
                  max_pole_magnitude: float | None = None, prefix: str = "") -> dict:
    """Every region block of a specification for one ``N``, keyed ``{prefix}sector`` etc."""
    blocks = {f"{prefix}sector": sector_block(N, min_damping_ratio)}
    if min_decay_rate is not None:
        blocks[f"{prefix}strip"] = strip_block(N, lyapunov, min_decay_rate)
    if max_pole_magnitude is not None:
        blocks[f"{prefix}disk"] = disk_block(N, lyapunov, max_pole_magnitude)
    return blocks


# --------------------------------------------------------------------------------------------
# Certificate checks
# --------------------------------------------------------------------------------------------
def block_margins(negative: Mapping[str, np.ndarray],
                  positive: Mapping[str, np.ndarray] = {}) -> dict[str, float]:
    """Scale-free margins of the numeric blocks of a certificate: the largest eigenvalue of
    ``S N S`` for blocks ``N`` that must be negative definite and minus the smallest of
    ``S P S`` for those that must be positive definite, with ``S = diag(|diag|)^-1/2``
    (Jacobi scaling). The solver's own point, unscaled and in its coordinates, is checked by
    :meth:`tcscframe.lmi.problem.LmiProblem.max_eigenvalues` instead.

    All negative means the certificate holds. The diagonal congruence changes no inertia
    (Sylvester), so the sign is exactly that of the block's own extreme eigenvalue, but it makes
    the number independent of the state scaling and lets ``eigvalsh`` resolve it: after the
    original-coordinate unscaling the raw blocks span many decades (condition numbers of 1e6 and
    more on the power-system models), where ``lambda_max/||N||`` sinks below round-off.
    """
    margins = {name: max_eigenvalue(_jacobi(block)) for name, block in negative.items()}
    margins.update({name: float(-np.linalg.eigvalsh(_jacobi(block))[0])
                    for name, block in positive.items()})
    return margins


def _jacobi(block):
    block = symmetrise(np.asarray(block, float))
    diagonal = np.abs(np.diag(block))
    floor = np.finfo(float).tiny + 1e-300 * np.max(diagonal, initial=0.0)
    scale = 1.0 / np.sqrt(np.maximum(diagonal, floor))
    return block * scale[:, None] * scale[None, :]


#: Margin (of the Jacobi-scaled block, whose diagonal has unit magnitude) below which a block
#: counts as definite: well above round-off, so that "certified" survives perturbation.
CERTIFICATE_TOLERANCE = -1e-9


@dataclass(frozen=True)
class CertificateCheck:
    """The verdict of :func:`certificate_check` and how it was reached.

    Parameters
    ----------
    holds : bool
        Every block's margin is finite and below ``tolerance``.
    blocks : int
        How many blocks were checked.
    worst_block : str or None
        The block with the largest margin (``None`` when there were none).
    worst_margin : float
        Its margin (dimensionless: an eigenvalue of the Jacobi-scaled block); ``nan`` when
        there were no blocks.
    tolerance : float
        The stated margin every block must beat.
    """

    holds: bool
    blocks: int
    worst_block: str | None
    worst_margin: float
    tolerance: float

    def describe(self) -> str:
        """One line for the record: what was checked, by what, against which margin."""
        if not self.blocks:
            return "not checked: no blocks to check (the solver returned no point)"
        return (f"eigenvalues of {self.blocks} Jacobi-scaled blocks at the returned matrices "
                f"(original coordinates): largest {self.worst_margin:.3g} at "
                f"{self.worst_block!r}, needs < {self.tolerance:g}; the solver's status "
                "plays no part")


def certificate_check(margins: Mapping[str, float],
                      tolerance: float = CERTIFICATE_TOLERANCE) -> CertificateCheck:
    """The one certificate rule: matrices are a certificate when every one of their defining
    inequalities holds by eigenvalues with the stated margin.

    ``margins`` are the block margins of :func:`block_margins` (or
    :func:`region_certificate_margins`) computed from the numeric matrices themselves, so the
    verdict is a fact about those matrices: whatever solver produced them and whatever its
    status said (``optimal``, ``optimal_inaccurate``, an iteration limit), they certify when
    and only when every margin is finite and below ``tolerance``. An empty mapping (no point
    returned) certifies nothing.
    """
    if not margins:
        return CertificateCheck(False, 0, None, float("nan"), tolerance)
    worst_block, worst = max(margins.items(),
                             key=lambda kv: np.inf if not np.isfinite(kv[1]) else kv[1])
    holds = all(np.isfinite(v) and v < tolerance for v in margins.values())
    return CertificateCheck(bool(holds), len(margins), worst_block, float(worst), tolerance)


def certified(margins: Mapping[str, float], tolerance: float = CERTIFICATE_TOLERANCE) -> bool:
    """``certificate_check(margins, tolerance).holds`` (:func:`certificate_check`)."""
    return certificate_check(margins, tolerance).holds


def region_certificate_margins(matrices: Mapping[str, np.ndarray], lyapunov: np.ndarray,
                               specification, form: str = "X") -> dict[str, float]:
    """Relative margins (see :func:`block_margins`) of the region LMIs of ``specification``
    for every named matrix ``M`` with one common Lyapunov matrix, plus its positivity.

    ``form="X"`` checks ``N = M X``; ``form="P"`` checks ``N = P M`` (the dual form, which
    certifies the same eigenvalue property because ``M`` and ``M^T`` share eigenvalues).
    """
    if form not in ("X", "P"):
        raise ValueError("form must be 'X' or 'P'")
    lyapunov = symmetrise(np.asarray(lyapunov, float))
    negative = {}
    for name, M in matrices.items():
        N = M @ lyapunov if form == "X" else lyapunov @ M
        negative.update(region_blocks(N, lyapunov, specification.min_damping_ratio,
                                      specification.min_decay_rate,
                                      specification.max_pole_magnitude, prefix=f"{name}:"))
    return block_margins(negative, {"lyapunov>0": lyapunov})


def condition_number(matrix) -> float:
    """The 2-norm condition number of a symmetric matrix: its largest over its smallest
    eigenvalue magnitude (infinite when singular); indefinite matrices included."""
    eig = np.abs(np.linalg.eigvalsh(symmetrise(np.asarray(matrix, float))))
    if eig.size == 0:
        return 1.0
    smallest = float(eig.min())
    return float(eig.max() / smallest) if smallest > 0 else np.inf


__all__ = ["CERTIFICATE_TOLERANCE", "CertificateCheck", "block_margins", "certificate_check",
           "certified", "condition_number",
           "disk_block", "region_blocks", "region_certificate_margins", "sector_block",
           "strip_block"]
