"""A strict reader of MATPOWER case files (``.m``, case format version 2), and their load flow.

What is read: ``mpc.version`` (must be ``'2'``), ``mpc.baseMVA``, ``mpc.bus`` (13 columns or
more), ``mpc.gen`` (10 or more), ``mpc.branch`` (11 or more); the columns beyond those are
optimal-power-flow results and limits, not used. Cost and naming fields (``gencost``,
``bus_name``, ``gentype``, ``genfuel``, ``areas``) are skipped. Anything else -- another field,
a statement that is not ``mpc.<field> = <value>;``, a row of the wrong width, a bus number that
does not exist -- is a one-line :class:`~tcscframe.errors.ModelError` naming ``FILE:LINE``.

Column meanings are MATPOWER's ``caseformat`` (Zimmerman et al. 2011; MATPOWER User's Manual,
appendix B): powers in MW/MVAr, angles in degrees, impedances in pu on ``baseMVA``. Isolated
buses (type 4) are left out of the load flow with their branches and generators, as MATPOWER's
``ext2int`` does; a PV bus without a generator in service is a PQ bus (MATPOWER ``bustypes``).

References
----------
R. D. Zimmerman, C. E. Murillo-Sanchez, R. J. Thomas, "MATPOWER: steady-state operations,
planning and analysis tools for power systems research and education", IEEE Trans. Power
Systems 26(1), 12-19, 2011.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tcscframe.errors import ModelError

from .loadflow import BusType, LoadFlowSolution, solve_load_flow
from .network import BranchTable, admittance_matrix, branch_table

#: Fields read, with the columns each row needs.
TABLE_COLUMNS = {"bus": 13, "gen": 10, "branch": 11}
#: Fields that a load flow does not use, skipped without a word.
SKIPPED_FIELDS = ("gencost", "bus_name", "gentype", "genfuel", "areas")

_ASSIGNMENT = re.compile(r"^mpc\.(\w+)\s*=\s*(.*)$")
_FUNCTION = re.compile(r"^function\s+(\w+\s*=\s*)?\w+\s*$")
_NUMBER = {"inf": np.inf, "+inf": np.inf, "-inf": -np.inf, "nan": np.nan}


@dataclass(frozen=True)
class MatpowerCase:
    """A MATPOWER case as read: the three tables (rows as in the file) and where each row was.

    Attributes
    ----------
    file : str
    base_mva : float
        System base, MVA.
    bus, gen, branch : ndarray (rows, columns)
        MATPOWER's columns (``caseformat``), units as in the file.
    bus_lines, gen_lines, branch_lines : tuple of int
        The 1-based file line of each row, for messages.
    gen_ids : tuple of str
        The machine identifier of each generator row (PSS/E ``ID``; ``()`` for a MATPOWER file).
    gen_source_impedance : ndarray complex or None
        PSS/E's ``ZSORCE = ZR + jZX`` per generator row, pu on its ``MBASE`` (``None`` for a
        MATPOWER file).
    load_parts : ndarray (buses, 4) or None
        PSS/E's constant-current and constant-admittance loads per bus row, ``IP, IQ, YP,
        YQ`` summed over its loads in service (MW, Mvar at 1 pu; ``None`` for a MATPOWER file).
    gen_regulated : tuple of int
        The bus number whose voltage each generator row holds at its ``Vg`` (PSS/E's
        ``IREG``; 0 or its own bus: its own; ``()`` for a MATPOWER file).
    """

    file: str
    base_mva: float
    bus: np.ndarray
    gen: np.ndarray
    branch: np.ndarray
    bus_lines: tuple
    gen_lines: tuple
    branch_lines: tuple
    gen_ids: tuple = ()
    gen_source_impedance: np.ndarray | None = None
    load_parts: np.ndarray | None = None
    gen_regulated: tuple = ()

    @property
    def bus_numbers(self) -> np.ndarray:
        return self.bus[:, 0].astype(int)

    def where(self, table: str, row: int) -> str:
        """``FILE:LINE`` of a row of ``table``."""
        return f"{self.file}:{getattr(self, table + '_lines')[row]}"


def _strip_comment(text: str) -> str:
    """The line without its ``%`` comment (a ``%`` inside a quoted string is kept)."""
    quoted = False
    for k, char in enumerate(text):
        if char == "'":
            quoted = not quoted
        elif char == "%" and not quoted:
            return text[:k]
    return text


def _parse_number(token: str, where: str) -> float:
    try:
        return _NUMBER[token.lower()] if token.lower() in _NUMBER else float(token)
    except ValueError:
        raise ModelError(f"{where}: {token!r} is not a number") from None


def _matrix_rows(body: list[tuple[int, str]], where: str):
    """Rows ``(line, values)`` of a matrix body (rows end at ``;`` or a line end)."""
    rows = []
    for line, text in body:
        for chunk in text.replace("...", " ").split(";"):
            tokens = chunk.replace(",", " ").split()
            if tokens:
                rows.append((line, [_parse_number(t, f"{where}:{line}") for t in tokens]))
    return rows


def _statements(path: Path, lines: list[str]):
    """``(field, first line, value text lines)`` per ``mpc.<field> = ...`` statement."""
    k = 0
    while k < len(lines):
        text = _strip_comment(lines[k]).strip()
        number = k + 1
        k += 1
        if not text or _FUNCTION.match(text):
            continue
        match = _ASSIGNMENT.match(text)
        if not match:
            raise ModelError(f"{path}:{number}: not a MATPOWER case statement "
                             f"(expected mpc.<field> = <value>;): {text[:60]!r}")
        field, value = match.group(1), match.group(2).strip()
        opener = value[:1]
        closer = {"[": "]", "{": "}"}.get(opener)
        body = [(number, value[1:])] if closer else [(number, value)]
        if closer:
            while closer not in body[-1][1]:
                if k >= len(lines):
                    raise ModelError(f"{path}:{number}: mpc.{field} opens {opener} and the "
                                     f"file ends before its {closer}")
                body.append((k + 1, _strip_comment(lines[k])))
                k += 1
            last_line, last = body[-1]
            end = last.index(closer)
            if last[end + 1:].strip() not in ("", ";"):
                raise ModelError(f"{path}:{last_line}: unexpected text after {closer}: "
                                 f"{last[end + 1:].strip()[:40]!r}")
            body[-1] = (last_line, last[:end])
        yield field, number, opener, body


def _table(path, field, number, opener, body):
    if opener != "[":
        raise ModelError(f"{path}:{number}: mpc.{field} must be a matrix [ ... ]")
    rows = _matrix_rows(body, str(path))
    need = TABLE_COLUMNS[field]
    if not rows:
        raise ModelError(f"{path}:{number}: mpc.{field} has no rows")
    width = len(rows[0][1])
    for line, values in rows:
        if len(values) != width:
            raise ModelError(f"{path}:{line}: mpc.{field} row has {len(values)} columns, the "
                             f"first row {width}")
    if width < need:
        raise ModelError(f"{path}:{number}: mpc.{field} has {width} columns, a MATPOWER "
                         f"{field} table needs at least {need}")
    return np.array([values for _, values in rows], float), tuple(line for line, _ in rows)


def read_matpower(path) -> MatpowerCase:
    """Read a MATPOWER ``.m`` case file (module docstring).

    Raises
    ------
    ModelError
        ``FILE:LINE`` and what is wrong, for anything that is not a version-2 case of the
        supported fields.
    """
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelError(f"{path}: cannot read the MATPOWER case ({exc})") from None
    found, tables = {}, {}
    for field, number, opener, body in _statements(path, lines):
        if field in SKIPPED_FIELDS:
            continue
        if field in found:
            raise ModelError(f"{path}:{number}: mpc.{field} is set twice (first on line "
                             f"{found[field]})")
        found[field] = number
        if field in TABLE_COLUMNS:
            tables[field] = _table(path, field, number, opener, body)
        elif field == "version":
            if body[0][1].strip().rstrip(";").strip() not in ("'2'", '"2"'):
                raise ModelError(f"{path}:{number}: MATPOWER case format version "
                                 f"{body[0][1].strip().rstrip(';')} is not supported (only '2')")
        elif field == "baseMVA":
            value = _parse_number(body[0][1].strip().rstrip(";").strip(), f"{path}:{number}")
            if not value > 0:
                raise ModelError(f"{path}:{number}: mpc.baseMVA must be positive, got {value}")
            tables["baseMVA"] = value
        else:
            raise ModelError(f"{path}:{number}: mpc.{field} is not supported (read: version, "
                             f"baseMVA, {', '.join(TABLE_COLUMNS)}; skipped: "
                             f"{', '.join(SKIPPED_FIELDS)})")
    for field in ("version", "baseMVA", *TABLE_COLUMNS):
        if field not in found:
            raise ModelError(f"{path}: mpc.{field} is missing")
    case = MatpowerCase(str(path), tables["baseMVA"], tables["bus"][0], tables["gen"][0],
                        tables["branch"][0], tables["bus"][1], tables["gen"][1],
                        tables["branch"][1])
    _validate(case)
    return case


def _validate(case: MatpowerCase) -> None:
    numbers = case.bus[:, 0]
    seen = {}
    for row, number in enumerate(numbers):
        if number != int(number) or number <= 0:
            raise ModelError(f"{case.where('bus', row)}: bus number {number:g} is not a "
                             "positive integer")
        if int(number) in seen:
            raise ModelError(f"{case.where('bus', row)}: bus {int(number)} is listed twice "
                             f"(first on line {case.bus_lines[seen[int(number)]]})")
        seen[int(number)] = row
        if case.bus[row, 1] not in (1, 2, 3, 4):
            raise ModelError(f"{case.where('bus', row)}: bus type {case.bus[row, 1]:g} is not "
                             "1 (PQ), 2 (PV), 3 (reference) or 4 (isolated)")
    for table, columns in (("gen", (0,)), ("branch", (0, 1))):
        data = getattr(case, table)
        for row in range(len(data)):
            for column in columns:
                if int(data[row, column]) not in seen:
                    raise ModelError(f"{case.where(table, row)}: bus {data[row, column]:g} "
                                     "is not in mpc.bus")
    if np.sum(case.bus[:, 1] == 3) != 1:
        raise ModelError(f"{case.file}: {int(np.sum(case.bus[:, 1] == 3))} reference buses "
                         "(type 3); a load flow needs exactly one")


@dataclass(frozen=True)
class MatpowerNetwork:
    """The in-service part of a case, in the library's terms (pu on ``base_mva``).

    Attributes
    ----------
    buses : ndarray of int
        Rows of ``case.bus`` kept (isolated buses left out); index ``k`` of every array below
        is bus row ``buses[k]``.
    branches : BranchTable
    shunt : ndarray complex
        ``(Gs + j Bs) / baseMVA`` per bus, pu.
    bus_type : ndarray of int
        :class:`BusType` after MATPOWER's rules (PV without a generator in service is PQ).
    generation, load : ndarray complex
        Scheduled generation (summed per bus) and load, pu.
    magnitude, angle : ndarray
        Start voltage: the generators' setpoint at PV and reference buses, pu; angle, rad.
    q_min, q_max : ndarray
        Summed generator Q limits per bus, pu.
    names : tuple of str
        ``bus<number>`` per bus.
    load_current, load_admittance : ndarray complex or None
        Constant-current ``(IP + j IQ)/SBASE`` and constant-admittance ``(YP - j YQ)/SBASE``
        loads per bus: the power they draw at 1 pu voltage, drawn ``|V|`` and ``|V|^2``
        times that at ``|V|`` (PSS/E's load model; ``None`` for a MATPOWER file).
    regulated : ndarray of int or None
        The bus (index) whose voltage each bus's generators hold (remote regulation, PSS/E's
        ``IREG``; ``None``: every bus its own); the held bus's ``magnitude`` is the setpoint.
    """

    buses: np.ndarray
    branches: BranchTable
    shunt: np.ndarray
    bus_type: np.ndarray
    generation: np.ndarray
    load: np.ndarray
    magnitude: np.ndarray
    angle: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    names: tuple
    load_current: np.ndarray | None = None
    load_admittance: np.ndarray | None = None
    regulated: np.ndarray | None = None

    def admittance_matrix(self, dense: bool = False):
        return admittance_matrix(len(self.buses), self.branches, self.shunt, dense=dense)


def matpower_network(case: MatpowerCase) -> MatpowerNetwork:
    """The load-flow data of ``case`` (MATPOWER's column conventions, isolated buses out)."""
    base = case.base_mva
    bus = case.bus
    kept = np.flatnonzero(bus[:, 1] != 4)
    index = {int(bus[row, 0]): k for k, row in enumerate(kept)}
    gen = case.gen
    on = (gen[:, 7] > 0) & np.array([int(b) in index for b in gen[:, 0]], bool)
    n = len(kept)
    at = np.array([index[int(b)] for b in gen[on, 0]], int)
    generation = np.zeros(n, complex)
    np.add.at(generation, at, (gen[on, 1] + 1j * gen[on, 2]) / base)
    q_min, q_max = np.zeros(n), np.zeros(n)
    np.add.at(q_max, at, gen[on, 3] / base)
    np.add.at(q_min, at, gen[on, 4] / base)
    bus_type = np.array([int(t) for t in bus[kept, 1]], int)
    has_gen = np.zeros(n, bool)
    has_gen[at] = True
    bus_type[(bus_type == BusType.PV) & ~has_gen] = BusType.PQ
    reference = np.flatnonzero(bus_type == BusType.SLACK)
    if reference.size != 1 or not has_gen[reference[0]]:
        raise ModelError(f"{case.file}: the reference bus is isolated or has no generator in "
                         "service")
    magnitude = bus[kept, 7].copy()
    # the generator's voltage setpoint holds at PV and reference buses (the first one listed),
    # or at the bus it regulates
    regulated = np.arange(n)
    for g in np.flatnonzero(on)[::-1]:
        k = index[int(gen[g, 0])]
        if bus_type[k] != BusType.PQ:
            held = int(case.gen_regulated[g]) if case.gen_regulated else 0
            target = k if held in (0, int(gen[g, 0])) else _held_bus(case, g, held, index,
                                                                      bus_type, k)
            if regulated[k] != k and regulated[k] != target:
                raise ModelError(f"{case.where('gen', g)}: generators at bus {int(gen[g, 0])} "
                                 "regulate different buses")
            regulated[k] = target
            magnitude[target] = gen[g, 5]
    branch = case.branch
    ends_on = np.array([int(f) in index and int(t) in index for f, t in branch[:, :2]], bool)
    in_service = (branch[:, 10] > 0) & ends_on
    safe = np.where(ends_on[:, None], branch[:, :2], bus[kept[0], 0])
    branches = branch_table(
        [index[int(b)] for b in safe[:, 0]], [index[int(b)] for b in safe[:, 1]],
        branch[:, 2], branch[:, 3], branch[:, 4], branch[:, 8], np.deg2rad(branch[:, 9]),
        in_service, labels=[f"{case.where('branch', k)}: branch {int(f)}-{int(t)}"
                            for k, (f, t) in enumerate(branch[:, :2])])
    parts = (None, None) if case.load_parts is None else (
        (case.load_parts[kept, 0] + 1j * case.load_parts[kept, 1]) / base,
        (case.load_parts[kept, 2] - 1j * case.load_parts[kept, 3]) / base)
    return MatpowerNetwork(
        kept, branches, (bus[kept, 4] + 1j * bus[kept, 5]) / base, bus_type, generation,
        (bus[kept, 2] + 1j * bus[kept, 3]) / base, magnitude, np.deg2rad(bus[kept, 8]),
        q_min, q_max,
        tuple(f"bus{int(b)}" for b in bus[kept, 0]), *parts,
        regulated if np.any(regulated != np.arange(n)) else None)


def _held_bus(case, g, held, index, bus_type, k):
    """The index of the bus generator row ``g`` (at bus index ``k``, not the swing bus)
    regulates remotely: a PQ bus in service."""
    where = case.where("gen", g)
    if bus_type[k] == BusType.SLACK:
        raise ModelError(f"{where}: the swing bus generator at bus {int(case.gen[g, 0])} "
                         f"regulates bus {held}; a swing bus holds its own voltage")
    if held not in index:
        raise ModelError(f"{where}: generator at bus {int(case.gen[g, 0])} regulates bus "
                         f"{held}, which is not a bus in service")
    r = index[held]
    if bus_type[r] != BusType.PQ:
        raise ModelError(f"{where}: generator at bus {int(case.gen[g, 0])} regulates bus "
                         f"{held}, which is not a PQ bus (a PV or swing bus holds its own "
                         "voltage)")
    return r



def _format_number(value: float) -> str:
    """A number as MATPOWER writes it: integers without a point, others exactly (``repr``)."""
    if np.isnan(value):
        return "NaN"
    if np.isinf(value):
        return "Inf" if value > 0 else "-Inf"
    return str(int(value)) if value == int(value) and abs(value) < 1e15 else repr(float(value))


def write_matpower(path, name: str, base_mva: float, bus, gen, branch,
                   header: str = "") -> Path:
    """Write a version-2 MATPOWER case file (``function mpc = <name>``) with the three tables
    (MATPOWER's columns, numbers written exactly with ``repr``); ``header`` becomes its leading
    comment lines (source, licence)."""
    path = Path(path)
    comment = "".join(f"%{(' ' + line) if line else ''}\n" for line in header.splitlines())
    parts = [f"function mpc = {name}\n", comment, "\nmpc.version = '2';\n",
             f"mpc.baseMVA = {_format_number(base_mva)};\n"]
    for field, table in (("bus", bus), ("gen", gen), ("branch", branch)):
        rows = "".join("\t" + "\t".join(_format_number(v) for v in row) + ";\n"
                       for row in np.asarray(table, float))
        parts.append(f"\n%% {field} data\nmpc.{field} = [\n{rows}];\n")
    path.write_text("".join(parts))
    return path


def matpower_load_flow(case: MatpowerCase, q_limits: bool = False, tolerance: float = 1e-10,
                       max_iterations: int = 30) -> tuple[MatpowerNetwork, LoadFlowSolution]:
    """Newton-Raphson load flow of ``case``; the solution's buses are ``network.buses``."""
    network = matpower_network(case)
    limits = {"q_min": network.q_min, "q_max": network.q_max} if q_limits else {}
    flow = solve_load_flow(network.admittance_matrix(), network.bus_type, network.generation,
                           network.load, (network.magnitude, network.angle),
                           tolerance=tolerance, max_iterations=max_iterations,
                           bus_names=network.names, load_current=network.load_current,
                           load_admittance=network.load_admittance,
                           regulated=network.regulated, **limits)
    return network, flow
