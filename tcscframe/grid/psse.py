"""A strict reader of PSS/E RAW power-flow files, versions 32 and 33 (the load-flow part).

The file is converted into MATPOWER's three tables (:class:`~tcscframe.grid.matpower.
MatpowerCase`, rows remembering their RAW line), so that the load flow and every consumer of a
MATPOWER case take it as they are. Read (PSS/E Program Operation Manual, "Power Flow Raw Data
File Contents", rev. 33; column meanings as MATPOWER's ``psse2mpc`` maps them):

- case identification ``IC, SBASE, REV, ...`` (REV 32 or 33; IC 0, a new case) and two title
  lines;
- buses ``I, 'NAME', BASKV, IDE, AREA, ZONE, OWNER, VM, VA, ...`` (IDE 1 PQ, 2 PV, 3 swing,
  4 isolated, as MATPOWER's types);
- loads ``I, ID, STATUS, AREA, ZONE, PL, QL, IP, IQ, YP, YQ, ...``: the constant-power part
  ``PL + j QL`` in MATPOWER's bus table, the constant-current part ``IP + j IQ`` and the
  constant-admittance part ``YP + j YQ`` (MW, Mvar at 1 pu voltage; ``IQ`` positive and
  ``YQ`` negative for an inductive load) summed per bus in ``load_parts``: the load flow
  draws ``(IP + j IQ)|V|`` and ``(YP - j YQ)|V|^2``, as PSS/E solves them (PSS/E's
  reduction of loads at low voltage, below ``PQBRAK``, is not applied);
- fixed shunts ``I, ID, STATUS, GL, BL`` (MW, Mvar at 1 pu, B > 0 capacitive);
- generators ``I, ID, PG, QG, QT, QB, VS, IREG, MBASE, ZR, ZX, RT, XT, GTAP, STAT, RMPCT, PT,
  PB, ...`` (``IREG`` not 0 nor I: the generator holds bus IREG at ``VS``, remote regulation,
  kept in ``gen_regulated`` for the load flow; the source impedance ``ZR + jZX`` is kept for
  the dynamics, RT, XT, GTAP are not used);
- non-transformer branches ``I, J, CKT, R, X, B, RATEA, RATEB, RATEC, GI, BI, GJ, BJ, ST, ...``
  (the line shunts GI + jBI, GJ + jBJ are added to the end buses' shunts);
- two-winding transformers (four lines, ``K = 0``): winding codes CW 1 (pu of the bus base kV),
  2 (kV), 3 (pu of the winding's nominal kV); impedance codes CZ 1 (pu on the system base),
  2 (pu on the winding base SBASE1-2); magnetising code CM 1 (MAG1 + jMAG2 pu at bus I). The
  branch is ``N = (t1/t2) e^{j ANG1}`` at bus I and ``(R + jX) t2^2`` in series (the PSS/E
  two-winding model, e.g. OpenIPSL's ``TwoWindingTransformer``);
- three-winding transformers (five lines, ``K`` not 0, STAT 0 or 1): the star equivalent, a
  PQ bus numbered after the file's buses (start voltage VMSTAR, ANSTAR) and three branches from
  buses I, J, K with their winding's ratio and angle there and ``Z1 = (Z12 + Z31 - Z23)/2``
  (and cyclically) in series, the same codes as above.

Ignored (no effect on a load flow): area, zone, owner, inter-area transfer, impedance
correction and multi-section line groupings. Refused with ``FILE:LINE`` (a one-line
:class:`~tcscframe.errors.ModelError`): a transformer with one winding out (STAT 2-4), CZ 3,
CM 2, DC lines of any
kind, FACTS devices, switched shunts, GNE devices, induction machines, and any record that does
not parse.
"""

from __future__ import annotations

import shlex
from pathlib import Path

import numpy as np

from tcscframe.errors import ModelError

from .matpower import MatpowerCase, _validate

#: Sections of a version-33 file after the transformers, in order, and whether records in
#: them are refused (True) or skipped (False).
_LATER_SECTIONS = (("area", False), ("two-terminal DC line", True), ("VSC DC line", True),
                   ("impedance correction", False), ("multi-terminal DC line", True),
                   ("multi-section line", False), ("zone", False),
                   ("inter-area transfer", False), ("owner", False), ("FACTS device", True),
                   ("switched shunt", True), ("GNE device", True), ("induction machine", True))


def _fields(text: str) -> list[str]:
    """The values of one record: comma or blank separated, quoted strings kept whole, a ``/``
    outside quotes starting a comment."""
    quoted, cut = False, len(text)
    for k, char in enumerate(text):
        if char == "'":
            quoted = not quoted
        elif char == "/" and not quoted:
            cut = k
            break
    lexer = shlex.shlex(text[:cut].replace(",", " , "), posix=True)
    lexer.whitespace_split, lexer.quotes = True, "'"
    values, current = [], None
    for token in lexer:
        if token == ",":
            values.append("" if current is None else current)
            current = None
        else:
            current = token
    if current is not None or values:
        values.append("" if current is None else current)
    return values


class _Records:
    """The file's records with their line numbers, read section by section."""

    def __init__(self, path: Path, lines: list[str]):
        self.path, self.lines, self.k = path, lines, 0

    def where(self, line: int) -> str:
        return f"{self.path}:{line}"

    def next(self) -> tuple[int, list[str]] | None:
        if self.k >= len(self.lines):
            return None
        self.k += 1
        return self.k, _fields(self.lines[self.k - 1])

    def section(self, name: str):
        """Records up to the ``0`` that ends the section (or ``Q``, or the end of the file)."""
        while True:
            record = self.next()
            if record is None:
                return
            line, values = record
            if not values:                          # a blank line is no record
                continue
            if values[0].strip().upper() == "Q":
                self.k = len(self.lines)
                return
            if values[0].strip() == "0":
                return
            yield line, values


def _number(values, index, where, default=None):
    if index >= len(values) or values[index].strip() == "":
        if default is None:
            raise ModelError(f"{where}: field {index + 1} is missing")
        return float(default)
    try:
        return float(values[index])
    except ValueError:
        raise ModelError(f"{where}: field {index + 1} {values[index]!r} is not a number") \
            from None


def _transformer(records, line, first, base_mva, kv_of):
    """A transformer's records as MATPOWER branch rows: one for a two-winding transformer
    (four lines), three to a star bus for a three-winding one (five lines; the star bus's
    number is filled in by the caller at row index 1 of each), with the magnetising shunt at
    bus I and, for a three-winding one, the star bus's start voltage ``(VMSTAR, ANSTAR)``."""
    where = records.where(line)
    third = int(_number(first, 2, where, 0))
    cw, cz, cm = (int(_number(first, k, where, 1)) for k in (4, 5, 6))
    if cz not in (1, 2) or cm != 1 or cw not in (1, 2, 3):
        raise ModelError(f"{where}: transformer codes CW={cw}, CZ={cz}, CM={cm} are not "
                         "supported (CW 1-3, CZ 1-2, CM 1)")
    status = int(_number(first, 11, where, 1))
    if status not in (0, 1):
        raise ModelError(f"{where}: transformer status STAT = {status} (one winding out of "
                         "service) is not supported; only 0 or 1")
    count = 4 if third == 0 else 5
    rest = []
    for _ in range(count - 1):
        record = records.next()
        if record is None:
            raise ModelError(f"{where}: the file ends inside this transformer's {count} lines")
        rest.append(record)
    (l2, impedance), windings = rest[0], rest[1:]
    w2 = records.where(l2)

    def series(k):
        """Impedance ``k`` of the second line (1-2, 2-3, 3-1) on the system base."""
        z = complex(_number(impedance, 3 * k, w2), _number(impedance, 3 * k + 1, w2))
        return z * base_mva / _number(impedance, 3 * k + 2, w2, base_mva) if cz == 2 else z

    def ratio(values, at, bus):
        t = _number(values, 0, records.where(at), 1.0)
        nominal = _number(values, 1, records.where(at), 0.0) or kv_of(bus, at)
        if cw == 2:
            return t / kv_of(bus, at)
        return t * nominal / kv_of(bus, at) if cw == 3 else t

    buses = [int(_number(first, k, where)) for k in (0, 1, 2)][:count - 2]
    ratios = [ratio(values, at, bus) for (at, values), bus in zip(windings, buses)]
    angles = [_number(values, 2, records.where(at), 0.0) for at, values in windings]
    shunt = (_number(first, 7, where, 0.0), _number(first, 8, where, 0.0))
    on = 1.0 if status > 0 else 0.0
    if third == 0:
        z, (t1, t2) = series(0), ratios
        return [[buses[0], buses[1], z.real * t2 ** 2, z.imag * t2 ** 2, 0.0, 0, 0, 0, t1 / t2,
                 angles[0], on, -360, 360]], shunt, None
    # the star equivalent of the three measured impedances (PSS/E's three-winding model;
    # Kundur 1994 sec. 6.2.2): Z1 = (Z12 + Z31 - Z23)/2 and cyclically, each winding a
    # two-winding transformer from its bus (ratio and angle there) to the star bus
    z12, z23, z31 = (series(k) for k in range(3))
    star = ((z12 + z31 - z23) / 2, (z12 + z23 - z31) / 2, (z23 + z31 - z12) / 2)
    rows = [[bus, 0, z.real, z.imag, 0.0, 0, 0, 0, t, angle, on, -360, 360]
            for bus, z, t, angle in zip(buses, star, ratios, angles)]
    start = (_number(impedance, 9, w2, 1.0), _number(impedance, 10, w2, 0.0))
    return rows, shunt, start


def read_psse_raw(path) -> MatpowerCase:
    """Read a PSS/E RAW file (versions 32, 33) into MATPOWER's tables (module docstring).

    Raises
    ------
    ModelError
        ``FILE:LINE`` and what is wrong or not supported.
    """
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelError(f"{path}: cannot read the RAW file ({exc})") from None
    records = _Records(path, lines)
    head = records.next()
    if head is None:
        raise ModelError(f"{path}: empty file")
    where = records.where(1)
    if int(_number(head[1], 0, where, 0)) != 0:
        raise ModelError(f"{where}: IC = {head[1][0]} (a change case) is not supported; only "
                         "IC = 0, a new case")
    base_mva = _number(head[1], 1, where, 100.0)
    revision = int(_number(head[1], 2, where, 33))
    if revision not in (32, 33):
        raise ModelError(f"{where}: RAW version {revision} is not supported (32, 33)")
    records.k = 3                                   # two title lines
    bus, bus_lines, kv = [], [], {}
    for line, v in records.section("bus"):
        w = records.where(line)
        number = int(_number(v, 0, w))
        kv[number] = _number(v, 2, w, 0.0)
        bus.append([number, _number(v, 3, w, 1), 0, 0, 0, 0, _number(v, 4, w, 1),
                    _number(v, 7, w, 1.0), _number(v, 8, w, 0.0), kv[number],
                    _number(v, 5, w, 1), _number(v, 9, w, 1.1), _number(v, 10, w, 0.9)])
        bus_lines.append(line)
    row_of = {int(b[0]): k for k, b in enumerate(bus)}
    load_parts = np.zeros((len(bus), 4))

    def bus_row(number, line):
        if number not in row_of:
            raise ModelError(f"{records.where(line)}: bus {number} is not in the bus data")
        return row_of[number]

    def kv_of(number, line):
        if kv.get(number, 0.0) <= 0:
            raise ModelError(f"{records.where(line)}: bus {number} has no base kV, needed "
                             "for this transformer's winding code")
        return kv[number]

    for line, v in records.section("load"):
        w = records.where(line)
        k = bus_row(int(_number(v, 0, w)), line)
        if _number(v, 2, w, 1) <= 0:
            continue
        load_parts[k] += [_number(v, c, w, 0.0) for c in (7, 8, 9, 10)]
        bus[k][2] += _number(v, 5, w, 0.0)
        bus[k][3] += _number(v, 6, w, 0.0)
    for line, v in records.section("fixed shunt"):
        w = records.where(line)
        k = bus_row(int(_number(v, 0, w)), line)
        if _number(v, 2, w, 1) > 0:
            bus[k][4] += _number(v, 3, w, 0.0)
            bus[k][5] += _number(v, 4, w, 0.0)
    gen, gen_lines, gen_ids, source, gen_regulated = [], [], [], [], []
    for line, v in records.section("generator"):
        w = records.where(line)
        number = int(_number(v, 0, w))
        bus_row(number, line)
        regulated = int(_number(v, 7, w, 0))
        if regulated not in (0, number):
            held = bus[bus_row(abs(regulated), line)]
            if bus[bus_row(number, line)][1] == 3:
                raise ModelError(f"{w}: the swing bus generator at bus {number} regulates bus "
                                 f"{abs(regulated)}; a swing bus holds its own voltage")
            if held[1] != 1:
                raise ModelError(f"{w}: generator at bus {number} regulates bus "
                                 f"{abs(regulated)}, which is not a PQ bus (a PV or swing bus "
                                 "holds its own voltage)")
        gen.append([number, _number(v, 2, w, 0.0), _number(v, 3, w, 0.0),
                    _number(v, 4, w, 9999.0), _number(v, 5, w, -9999.0),
                    _number(v, 6, w, 1.0), _number(v, 8, w, base_mva),
                    1.0 if _number(v, 14, w, 1) > 0 else 0.0, _number(v, 16, w, 9999.0),
                    _number(v, 17, w, -9999.0)])
        gen_lines.append(line)
        gen_regulated.append(abs(regulated))
        gen_ids.append(v[1].strip() if len(v) > 1 else "1")
        source.append(_number(v, 9, w, 0.0) + 1j * _number(v, 10, w, 1.0))
    branch, branch_lines = [], []
    for line, v in records.section("branch"):
        w = records.where(line)
        i, j = int(_number(v, 0, w)), abs(int(_number(v, 1, w)))   # J < 0: metered at I
        ki, kj = bus_row(i, line), bus_row(j, line)
        in_service = _number(v, 13, w, 1) > 0
        branch.append([i, j, _number(v, 3, w), _number(v, 4, w), _number(v, 5, w, 0.0),
                       _number(v, 6, w, 0.0), _number(v, 7, w, 0.0), _number(v, 8, w, 0.0),
                       0.0, 0.0, 1.0 if in_service else 0.0, -360, 360])
        branch_lines.append(line)
        if in_service:
            for k, g, b in ((ki, 9, 10), (kj, 11, 12)):
                bus[k][4] += _number(v, g, w, 0.0) * base_mva
                bus[k][5] += _number(v, b, w, 0.0) * base_mva
    next_star = max(row_of) + 1
    for line, v in records.section("transformer"):
        rows, (g, b), star = _transformer(records, line, v, base_mva, kv_of)
        if star is not None:
            # the star bus, a PQ bus of its own (numbered after every bus of the file), in
            # the area and zone of bus I
            first_bus = bus[bus_row(int(rows[0][0]), line)]
            row_of[next_star] = len(bus)
            bus.append([next_star, 1, 0, 0, 0, 0, first_bus[6], star[0], star[1], 0.0,
                        first_bus[10], 1.1, 0.9])
            bus_lines.append(line)
            for row in rows:
                row[1] = next_star
            next_star += 1
        for row in rows:
            bus_row(int(row[0]), line)
            bus_row(int(row[1]), line)
            branch.append(row)
            branch_lines.append(line)
        if rows[0][10] > 0:
            bus[row_of[int(rows[0][0])]][4] += g * base_mva
            bus[row_of[int(rows[0][0])]][5] += b * base_mva
    for name, refused in _LATER_SECTIONS:
        for line, _ in records.section(name):
            if refused:
                raise ModelError(f"{records.where(line)}: {name} data is not supported")
    if not bus or not gen or not branch:
        raise ModelError(f"{path}: a load flow needs buses, generators and branches")
    # the star buses of three-winding transformers were appended after the loads were read
    load_parts = np.vstack([load_parts, np.zeros((len(bus) - len(load_parts), 4))])
    case = MatpowerCase(str(path), base_mva, np.array(bus, float), np.array(gen, float),
                        np.array(branch, float), tuple(bus_lines), tuple(gen_lines),
                        tuple(branch_lines), tuple(gen_ids), np.array(source, complex),
                        load_parts if np.any(load_parts) else None, tuple(gen_regulated))
    _validate(case)
    return case
