"""The contract every dynamic component of :mod:`tcscframe.grid` fulfils.

A component is a block with named ports,

    dx/dt = f(x, u),        y = h(x, u),

its state ``x``, inputs ``u`` and outputs ``y`` named by :attr:`Block.states`,
:attr:`Block.inputs` and :attr:`Block.outputs`. An assembler lays out the states of every
block of a system, connects an output to the inputs of the same name at the same device
(a generator's exciter output ``Efd`` to its machine's input ``Efd``), and closes the
network equations on the machines' current injections. Linearisation needs only the four
partial-derivative matrices of each block (:class:`BlockJacobians`), written analytically;
``tcscframe.testing.components.check_block_jacobians`` compares them with central
differences.

Port names (:data:`PORTS`) are shared so that blocks written independently connect. Units:
per unit on the *machine's* base (its MVA rating ``S_n`` and rated voltage) for every
quantity of a machine, exciter, stabiliser or governor, speeds in pu of the rated speed,
angles in rad, time in s; the network side of a machine (``V_re``, ``V_im``, ``I_re``,
``I_im``) is in pu on the *system* base in the network's common reference frame, and the
machine converts with its own ``S_n / S_base``.

Limits (windup and non-windup) are part of the block's ``f``: at a steady state off every
limit the derivatives are those of the unlimited block; a block whose steady state sits on a
limit says so from :meth:`Block.initialise` (``ModelError`` naming the device and limit)
rather than returning a linearisation that ignores it.

References
----------
IEEE Std 421.5-2016, *Recommended Practice for Excitation System Models for Power System
Stability Studies*. P. W. Sauer, M. A. Pai, *Power System Dynamics and Stability*, 1998.
Siemens PTI, *PSS/E Model Library*. J. H. Chow, K. W. Cheung, *A toolbox for power system
dynamics and control engineering education and research*, IEEE Trans. Power Syst., 1992
(PST).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

#: Port names shared by independently written blocks (all on the machine base unless noted).
PORTS: Mapping[str, str] = {
    "V_re": "network voltage at the machine's bus, real part, pu on the system base",
    "V_im": "network voltage at the machine's bus, imaginary part, pu on the system base",
    "I_re": "current injected into the network, real part, pu on the system base",
    "I_im": "current injected into the network, imaginary part, pu on the system base",
    "delta": "rotor angle, rad, in the network's reference frame",
    "omega": "rotor speed, pu of rated speed (1 at steady state)",
    "Pe": "electrical power (air-gap), pu on the machine base",
    "Qe": "reactive power output, pu on the machine base",
    "Pm": "mechanical power, pu on the machine base",
    "Efd": "field voltage, pu on the machine base (non-reciprocal: 1 pu gives 1 pu open-"
           "circuit terminal voltage on the air-gap line)",
    "Ifd": "field current, pu on the same non-reciprocal base as Efd",
    "Vt": "terminal voltage magnitude, pu",
    "Vref": "exciter voltage reference, pu (a set point: solved at initialisation)",
    "Vs": "stabiliser output added at the exciter's summing junction, pu",
    "Pref": "governor load reference, pu on the machine base (a set point)",
}


@dataclass(frozen=True)
class BlockJacobians:
    """Partial derivatives of a block at ``(x, u)``.

    Attributes
    ----------
    fx : ndarray, shape (n_states, n_states)
        ``df/dx``, 1/s.
    fu : ndarray, shape (n_states, n_inputs)
        ``df/du``.
    hx : ndarray, shape (n_outputs, n_states)
        ``dh/dx``.
    hu : ndarray, shape (n_outputs, n_inputs)
        ``dh/du``.
    """

    fx: np.ndarray
    fu: np.ndarray
    hx: np.ndarray
    hu: np.ndarray


@runtime_checkable
class Block(Protocol):
    """A dynamic component with named ports (see the module docstring for units).

    Attributes
    ----------
    name : str
        The device it models, used in errors and signal names (``"G3.EXST1"``).
    states, inputs, outputs : tuple of str
        Names of ``x``, ``u`` and ``y`` in order; ``inputs`` and ``outputs`` use the names of
        :data:`PORTS` where one fits.
    """

    name: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    def f(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """State derivatives ``dx/dt``, shape ``(n_states,)``."""
        ...

    def h(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Outputs ``y``, shape ``(n_outputs,)``."""
        ...

    def jacobians(self, x: np.ndarray, u: np.ndarray) -> BlockJacobians:
        """Analytic partial derivatives at ``(x, u)``."""
        ...

    def initialise(self, known: Mapping[str, float]) -> tuple[np.ndarray, dict[str, float]]:
        """Steady state from the ports its neighbours fix.

        Parameters
        ----------
        known : mapping of port name to value
            What the steady state fixes (for a machine: ``V_re, V_im, I_re, I_im`` from the
            load flow; for an exciter: ``Efd`` and ``Vt`` from its machine; for a governor:
            ``Pm`` and ``omega``; for a stabiliser: its inputs).

        Returns
        -------
        x0 : ndarray
            States with ``f(x0, u0) = 0``.
        ports : dict of str to float
            Every other input and output at that steady state (a machine returns ``Efd`` and
            ``Pm``; an exciter its ``Vref``; a governor its ``Pref``), so that ``u0`` and
            ``h(x0, u0)`` can be assembled from ``known`` and ``ports`` together.

        Raises
        ------
        ModelError
            When no steady state exists within the block's limits (naming the limit).
        """
        ...
