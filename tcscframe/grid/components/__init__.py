"""Dynamic components of a power system: machines, exciters, stabilisers, governors, FACTS.

Every component is a :class:`~tcscframe.grid.components.base.Block`: named states, named
inputs and outputs (its ports), ``dx/dt = f(x, u)``, ``y = h(x, u)`` with analytic partial
derivatives, and an initialisation from the steady state its neighbours impose. An assembler
connects blocks by port name; :func:`tcscframe.testing.components.check_block_jacobians`
checks any block's derivatives against finite differences.
"""

from .base import Block, BlockJacobians, PORTS

__all__ = ["Block", "BlockJacobians", "PORTS"]
