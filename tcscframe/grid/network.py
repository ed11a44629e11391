"""Branch admittances, bus admittance matrix and series devices.

Branch model (the pi model of MATPOWER's ``makeYbus``, Zimmerman et al. 2011, and PST's
``y_sparse.m``): series admittance ``y = 1/(r + jx)``, half of the total charging ``jb/2`` at
each end, an ideal transformer at the *from* end with the complex ratio
``N = tap e^{j shift}`` (tap 0 means 1), so that

    Yff = (y + jb/2) / |N|^2,   Yft = -y / conj(N),   Ytf = -y / N,   Ytt = y + jb/2.

``shift`` follows MATPOWER's sign (a positive shift makes the from-bus voltage lead); PST's
case files use the opposite sign, which its reader negates. Bus shunts ``G + jB`` (pu at 1 pu
voltage) are added to the diagonal.

A series device (a TCSC) is a variable reactance in series with one branch's series impedance:
the branch's charging stays at its ends, and :class:`Network` keeps the rest of the Y-bus fixed
so that the matrix for any device reactance is one 2x2 stamp away.

References
----------
R. D. Zimmerman, C. E. Murillo-Sanchez, R. J. Thomas, "MATPOWER: steady-state operations,
planning and analysis tools for power systems research and education", IEEE Trans. Power
Systems 26(1), 12-19, 2011.
J. H. Chow, K. W. Cheung, "A toolbox for power system dynamics and control engineering
education and research", IEEE Trans. Power Systems 7(4), 1559-1564, 1992 (PST).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.sparse as sp

from tcscframe.errors import ModelError


@dataclass(frozen=True)
class BranchTable:
    """Branch data, one entry per branch (arrays of equal length).

    Attributes
    ----------
    from_bus, to_bus : ndarray of int
        0-based bus indices of the two ends (the transformer is at the from end).
    resistance, reactance : ndarray of float
        Series impedance ``r + jx``, pu on the system base.
    charging : ndarray of float
        Total line-charging susceptance ``b``, pu (half at each end).
    tap : ndarray of float
        Off-nominal turns ratio at the from end, pu (0 means 1, as MATPOWER and PST write it).
    shift : ndarray of float
        Phase shift of the from-end transformer, rad, MATPOWER's sign.
    in_service : ndarray of bool
        Branches out of service contribute nothing.
    labels : tuple of str
        A name per branch for messages (e.g. ``"line7-8"``).
    """

    from_bus: np.ndarray
    to_bus: np.ndarray
    resistance: np.ndarray
    reactance: np.ndarray
    charging: np.ndarray
    tap: np.ndarray
    shift: np.ndarray
    in_service: np.ndarray
    labels: tuple = ()

    def __len__(self) -> int:
        return len(self.from_bus)

    def label(self, k: int) -> str:
        return self.labels[k] if self.labels else f"branch {k + 1}"

    def with_service(self, in_service: np.ndarray) -> "BranchTable":
        """The same branches with another in-service mask."""
        return BranchTable(self.from_bus, self.to_bus, self.resistance, self.reactance,
                           self.charging, self.tap, self.shift,
                           np.asarray(in_service, bool), self.labels)


def branch_table(from_bus, to_bus, resistance, reactance, charging=None, tap=None, shift=None,
                 in_service=None, labels: Sequence[str] = ()) -> BranchTable:
    """:class:`BranchTable` from array-likes, with the defaults of a plain line (no charging,
    nominal tap, no shift, in service)."""
    n = len(from_bus)

    def column(values, default, dtype=float):
        return np.full(n, default, dtype) if values is None else np.asarray(values, dtype)

    return BranchTable(np.asarray(from_bus, int), np.asarray(to_bus, int),
                       column(resistance, 0.0), column(reactance, 0.0), column(charging, 0.0),
                       column(tap, 1.0), column(shift, 0.0), column(in_service, True, bool),
                       tuple(labels))


@dataclass(frozen=True)
class BranchAdmittances:
    """Each branch as its 2x2 admittance: ``I_from = yff V_f + yft V_t``,
    ``I_to = ytf V_f + ytt V_t`` (pu on the system base; zero for a branch out of service).
    """

    from_bus: np.ndarray
    to_bus: np.ndarray
    yff: np.ndarray
    yft: np.ndarray
    ytf: np.ndarray
    ytt: np.ndarray


def branch_admittances(branches: BranchTable, series_open: Sequence[int] = ()) \
        -> BranchAdmittances:
    """The 2x2 admittances of every branch (module docstring).

    ``series_open`` lists branches whose series element is left out (only their charging is
    kept): the branches that carry a :class:`SeriesDevice`.

    Raises
    ------
    ModelError
        For an in-service branch of zero series impedance, naming it.
    """
    series_ff, series_ft, series_tf, series_tt, _, charging = _branch_parts(branches,
                                                                           series_open)
    ratio = np.abs(np.exp(1j * branches.shift) / _taps(branches)) ** 2
    return BranchAdmittances(branches.from_bus, branches.to_bus,
                             ratio * (series_tt + charging), series_ft, series_tf,
                             series_tt + charging)


def _taps(branches: BranchTable) -> np.ndarray:
    return np.where(np.abs(branches.tap) > 0, branches.tap, 1.0)


def _branch_parts(branches: BranchTable, series_open: Sequence[int] = ()):
    """The series and charging parts of each branch's 2x2 admittance, zero out of service."""
    z = branches.resistance + 1j * branches.reactance
    zero = (np.abs(z) == 0) & branches.in_service
    zero[list(series_open)] = False
    if np.any(zero):
        raise ModelError(f"{branches.label(int(np.flatnonzero(zero)[0]))} has zero impedance")
    closed = branches.in_service.copy()
    closed[list(series_open)] = False
    y = np.zeros(len(branches), complex)
    y[closed] = 1.0 / z[closed]
    # 1/conj(N) = e^{j shift}/tap
    a = np.exp(1j * branches.shift) / _taps(branches)
    ratio = np.abs(a) ** 2
    charging = np.where(branches.in_service, 0.5j * branches.charging, 0.0)
    return ratio * y, -a * y, -np.conj(a) * y, y, ratio * charging, charging


def admittance_matrix(n_buses: int, branches: BranchTable, shunt=None, dense: bool = False,
                      series_open: Sequence[int] = (), by_branch: bool = False):
    """Bus admittance matrix (n_buses x n_buses), sparse CSR or, with ``dense``, an ndarray.

    Parameters
    ----------
    n_buses : int
    branches : BranchTable
    shunt : array (n_buses,) complex, optional
        Shunt admittance ``G + jB`` of each bus, pu.
    dense : bool
        An ndarray instead of a CSR matrix (the same numbers).
    series_open : sequence of int
        As in :func:`branch_admittances`.
    by_branch : bool
        The order in which the entries are summed. ``False``: MATPOWER's
        ``Cf' Yf + Ct' Yt + diag(Ysh)``, end blocks ``Yff``, ``Yft``, ``Ytf``, ``Ytt`` over all
        branches, then the shunts. ``True``: branch after branch, its series part then its
        charging, then the shunts (a stamping loop). The two matrices agree to rounding; the
        choice only fixes the rounding, so that a plugin keeps the bits it was validated with.
    """
    f, t = branches.from_bus, branches.to_bus
    diagonal = np.zeros(n_buses, complex) if shunt is None else np.asarray(shunt, complex)
    if by_branch:
        parts = _branch_parts(branches, series_open)
        # per branch: (f,f), (f,t), (t,f), (t,t) of the series part, (f,f), (t,t) of charging
        rows = np.column_stack([f, f, t, t, f, t]).ravel()
        cols = np.column_stack([f, t, f, t, f, t]).ravel()
        values = np.column_stack(parts).ravel()
        keep = np.ones(values.size, bool)
        keep.reshape(-1, 6)[:, :4] &= (parts[3] != 0)[:, None]    # no series part: no entry
        rows, cols, values = rows[keep], cols[keep], values[keep]
    else:
        ends = branch_admittances(branches, series_open)
        rows = np.concatenate([f, f, t, t])
        cols = np.concatenate([f, t, f, t])
        values = np.concatenate([ends.yff, ends.yft, ends.ytf, ends.ytt])
    rows = np.concatenate([rows, np.arange(n_buses)])
    cols = np.concatenate([cols, np.arange(n_buses)])
    values = np.concatenate([values, diagonal])
    if dense:
        matrix = np.zeros((n_buses, n_buses), complex)
        np.add.at(matrix, (rows, cols), values)
        return matrix
    return sp.csr_matrix((values, (rows, cols)), shape=(n_buses, n_buses))


@dataclass(frozen=True)
class SeriesDevice:
    """A variable series reactance (TCSC) in series with a branch's series impedance.

    Attributes
    ----------
    name : str
        For messages.
    from_bus, to_bus : int
        0-based indices of the branch's ends.
    line_impedance : complex
        Series impedance of the branch it sits in, pu.
    """

    name: str
    from_bus: int
    to_bus: int
    line_impedance: complex

    def admittance(self, reactance: float) -> complex:
        """Series admittance ``1/(z - jX)`` of the branch with the device at ``reactance``
        (pu, positive = capacitive)."""
        impedance = self.line_impedance - 1j * reactance
        if abs(impedance) < 1e-9:
            raise ModelError(f"{self.name} reactance {reactance} cancels the line impedance")
        return 1.0 / impedance


@dataclass(frozen=True)
class Network:
    """A Y-bus split into its fixed part and the stamps of its series devices.

    Attributes
    ----------
    n_buses : int
    fixed : scipy.sparse.csr_matrix (n_buses, n_buses)
        Every branch and shunt except the series element of the devices' branches, pu.
    devices : tuple of SeriesDevice
    """

    n_buses: int
    fixed: sp.csr_matrix
    devices: tuple

    def admittance_matrix(self, reactances: Sequence[float] = ()) -> sp.csr_matrix:
        """The full Y-bus with device ``k`` at ``reactances[k]`` (pu; missing ones 0)."""
        rows, cols, values = [], [], []
        for k, device in enumerate(self.devices):
            y = device.admittance(reactances[k] if k < len(reactances) else 0.0)
            i, j = device.from_bus, device.to_bus
            rows += [i, i, j, j]
            cols += [i, j, i, j]
            values += [y, -y, -y, y]
        extra = sp.csr_matrix((np.array(values, complex), (rows, cols)),
                              shape=(self.n_buses, self.n_buses))
        return (self.fixed + extra).tocsr()


def build_network(n_buses: int, branches: BranchTable, shunt=None,
                  device_branches: Sequence[tuple[str, int]] = (),
                  by_branch: bool = False) -> Network:
    """:class:`Network` of ``branches`` and bus ``shunt`` (pu), with a series device named
    ``name`` on each branch index of ``device_branches`` (``by_branch`` as in
    :func:`admittance_matrix`)."""
    series_open = [k for _, k in device_branches]
    fixed = admittance_matrix(n_buses, branches, shunt, series_open=series_open,
                              by_branch=by_branch)
    devices = tuple(SeriesDevice(name, int(branches.from_bus[k]), int(branches.to_bus[k]),
                                 complex(branches.resistance[k] + 1j * branches.reactance[k]))
                    for name, k in device_branches)
    return Network(n_buses, fixed, devices)
