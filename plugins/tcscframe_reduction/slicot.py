"""Balanced truncation through SLICOT (``AB09AD``) via slycot, the reference implementation.

slycot is GPL-2.0 and therefore an optional extra (``pip install tcscframe[slicot]``); the
plugin is registered always and reported as unavailable without it. The conformance tests hold
it against the SciPy :class:`~tcscframe_reduction.reducers.BalancedTruncation`.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from tcscframe.errors import ReductionError

from .reducers import SplitParameters, _SplitReducer, _discarded_bound


class SlicotParameters(SplitParameters):
    scale: bool = Field(True, description="let SLICOT scale the system first (EQUIL='S')")


class SlicotBalancedTruncation(_SplitReducer):
    """Balanced truncation by SLICOT's ``AB09AD`` (square-root method, ``JOB='B'``) on the
    stable part; the unstable and imaginary-axis part is split off and kept exactly as by the
    SciPy reducers (the same split, so that the two differ only in the balancing).

    The balancing-free variant (``JOB='N'``) is not offered: with slycot 0.7.1 it corrupts the
    heap (glibc aborts with "munmap_chunk(): invalid pointer" at the next garbage collection,
    seen for n = 8, nr = 7 or 8), most likely an undersized integer workspace in the wrapper.
    """

    name = "slicot-balanced-truncation"
    Parameters = SlicotParameters
    requires = ("slycot",)
    licence_note = "GPL-2.0 via slycot"
    summary = "Balanced truncation by SLICOT AB09AD (optional, GPL-2.0 via slycot)"

    def _reduce_stable(self, stable, order, plant_models):
        from slycot import ab09ad  # optional dependency: imported only when used

        A, B, C = stable.A, stable.B, stable.C
        n, m, p = A.shape[0], B.shape[1], C.shape[0]
        job = "B"  # see the class docstring: JOB='N' corrupts memory in slycot 0.7.1
        equil = "S" if self.parameters.scale else "N"
        try:
            # AB09AD returns at once for NR = 0 without the Hankel singular values: ask for
            # order 1 and keep only the feedthrough then (truncation to order 0 is D).
            nr, Ar, Br, Cr, hsv = ab09ad("C", job, equil, n, m, p, np.asfortranarray(A),
                                         np.asfortranarray(B), np.asfortranarray(C),
                                         nr=max(order, 1), tol=0.0)
        except Exception as exc:  # slycot raises its own SlycotArithmeticError etc.
            raise ReductionError(f"SLICOT AB09AD failed: {exc}") from exc
        if order == 0:
            nr, Ar, Br, Cr = 0, np.zeros((0, 0)), np.zeros((0, m)), np.zeros((p, 0))
        if nr != order:
            raise ReductionError(
                f"order {order} exceeds the minimal order {nr} of the stable part found by "
                "SLICOT (its other Hankel singular values are negligible); ask for a lower "
                "order or the full order")
        return (Ar[:nr, :nr], Br[:nr], Cr[:, :nr], stable.D.copy(), hsv,
                _discarded_bound(hsv, order), ["SLICOT AB09AD (square-root)"])
