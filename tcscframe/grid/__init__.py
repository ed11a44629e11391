"""Power-system network models shared by every grid plugin (a domain layer of the core).

- :mod:`~tcscframe.grid.network`: branch pi models with taps and phase shifters, bus shunts,
  the bus admittance matrix, series devices (a TCSC in series with a branch);
- :mod:`~tcscframe.grid.islands`: the islands of a network, named in a one-line error;
- :mod:`~tcscframe.grid.loadflow`: one Newton-Raphson load flow (PQ/PV/slack buses, Q limits
  with PV-to-PQ switching, distributed slack, remote voltage regulation, constant-current and
  constant-admittance load parts);
- :mod:`~tcscframe.grid.loads`: ZIP loads as current injections with their partial derivatives
  (PST's ``load_con`` shares, PSS/E's load parts);
- :mod:`~tcscframe.grid.matpower`: a strict reader of MATPOWER ``.m`` case files;
- :mod:`~tcscframe.grid.psse`: a strict reader of PSS/E RAW files (v32, v33; load-flow data,
  three-winding transformers as their star equivalent);
- :mod:`~tcscframe.grid.dyr`: the records of a PSS/E DYR file with their lines;
- :mod:`~tcscframe.grid.components`: dynamic blocks with named ports (machines in
  ``components.machines``, FACTS devices in ``components.facts``) and the assembler that
  connects them to the network (``components.assembly``, ``components.devices``).

Units: pu on the system base (MVA base of the case), angles in rad, unless a name says
otherwise. Nothing here imports a plugin.
"""

from .dyr import DyrRecord, read_dyr
from .islands import check_single_island, islands
from .loadflow import BusType, LoadFlowSolution, newton_raphson, solve_load_flow
from .loads import ZipLoads, ZipShares
from .matpower import (MatpowerCase, MatpowerNetwork, matpower_load_flow, matpower_network,
                       read_matpower, write_matpower)
from .psse import read_psse_raw
from .network import (BranchAdmittances, BranchTable, Network, SeriesDevice, admittance_matrix,
                      branch_admittances, branch_table, build_network)

__all__ = [
    "check_single_island", "islands",
    "BusType", "LoadFlowSolution", "newton_raphson", "solve_load_flow",
    "ZipLoads", "ZipShares",
    "BranchAdmittances", "BranchTable", "Network", "SeriesDevice", "admittance_matrix",
    "branch_admittances", "branch_table", "build_network",
    "MatpowerCase", "MatpowerNetwork", "matpower_load_flow", "matpower_network",
    "read_matpower", "write_matpower", "read_psse_raw", "DyrRecord", "read_dyr",
]
