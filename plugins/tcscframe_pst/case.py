"""A PST case as typed arrays: the tables of a case file with the user's overrides applied,
checked for consistency, with every unsupported model reported by table and row.

Column meanings are in :mod:`tcscframe_pst.columns`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from tcscframe.errors import ModelError

from .columns import (BUS, EXCITER, LINE, LOAD, MACHINE, OPTIONAL, PSS, SIMULATION_ONLY,
                      TABLES, TCSC, UNSUPPORTED, column_values)
from .reader import CaseFileError, Table, read_case_file

CASES_DIR = Path(__file__).resolve().parent / "cases"
#: Exciter types of ``exc_con`` column 1 and the PST model file each stands for.
EXCITER_MODELS = {0: "smpexc", 1: "exc_dc12 (DC1)", 2: "exc_dc12 (DC2)", 3: "exc_st3"}
#: Turbine models of ``tg_con`` column 1 and the PST model file each stands for.
GOVERNOR_MODELS = {1: "tg", 2: "tg_hydro"}
SUPPORTED_EXCITERS = (0, 1, 2, 3)


def resolve_case_file(name: str) -> Path:
    """A shipped case by name (``data16m`` or ``data16m.m``, see ``cases/README.md``) or a
    path to a file (absolute, or relative to the current directory)."""
    path = Path(name).expanduser()
    if path.is_file():
        return path.resolve()
    for candidate in (CASES_DIR / name, CASES_DIR / f"{name}.m"):
        if candidate.is_file() and candidate.parent == CASES_DIR:
            return candidate
    shipped = sorted(p.stem for p in CASES_DIR.glob("*.m"))
    raise ModelError(f"PST case file {name!r} not found (neither a file nor a shipped case; "
                     f"shipped cases: {', '.join(shipped)})")


@dataclass(frozen=True)
class PstCase:
    """The data of one case, in PST's units (pu on the system base unless said otherwise).

    Attributes
    ----------
    file : str
    base_mva : float
        System base (PST's ``basmva``, 100 MVA).
    bus, line, machine, exciter, pss, load, tcsc, svc, governor : dict field -> ndarray
        One array per column (see :mod:`tcscframe_pst.columns`), rows as in the file after
        the overrides.
    line_labels : tuple of str
        ``"8-9"`` per line, ``"9-30/2"`` for the second circuit between the same buses.
    ignored : tuple of str
        Tables that were present and dropped (``sw_con``, ``ignore_tables``).
    """

    file: str
    base_mva: float
    bus: Mapping[str, np.ndarray]
    line: Mapping[str, np.ndarray]
    machine: Mapping[str, np.ndarray]
    exciter: Mapping[str, np.ndarray]
    pss: Mapping[str, np.ndarray]
    load: Mapping[str, np.ndarray]
    tcsc: Mapping[str, np.ndarray]
    svc: Mapping[str, np.ndarray]
    line_labels: tuple[str, ...]
    ignored: tuple[str, ...] = field(default=())
    governor: Mapping[str, np.ndarray] = field(default_factory=dict)

    @property
    def n_buses(self) -> int:
        return len(self.bus["number"])

    @property
    def n_machines(self) -> int:
        return len(self.machine["number"])

    def bus_index(self, numbers) -> np.ndarray:
        """0-based rows of bus numbers (a ModelError for an unknown number)."""
        lookup = {int(n): k for k, n in enumerate(self.bus["number"])}
        try:
            return np.array([lookup[int(n)] for n in np.atleast_1d(numbers)], int)
        except KeyError as exc:
            raise ModelError(f"{self.file}: bus {exc.args[0]} is not in the bus table") from None

    def machine_index(self, numbers) -> np.ndarray:
        lookup = {int(n): k for k, n in enumerate(self.machine["number"])}
        try:
            return np.array([lookup[int(n)] for n in np.atleast_1d(numbers)], int)
        except KeyError as exc:
            raise ModelError(f"{self.file}: machine {exc.args[0]} is not in mac_con") from None


def _table(tables: dict, name: str, override, file: str) -> Table | None:
    """The table ``name`` after an override: a list of rows, ``[]``, or the name of another
    table of the same file (``exc_con: exc_con1``)."""
    if override is None:
        return tables.get(name)
    if isinstance(override, str):
        if override not in tables:
            raise ModelError(f"{file}: override {name}: {override!r} is not a table of the file "
                             f"(tables: {', '.join(tables)})")
        source = tables[override]
        return Table(name, source.values, source.line, source.row_lines)
    rows = [list(map(float, r)) for r in override]
    if rows and len({len(r) for r in rows}) > 1:
        raise ModelError(f"override {name}: every row must have the same number of entries")
    values = np.array(rows, float) if rows else np.zeros((0, 0))
    return Table(name, values, 0, ())


def _check_unsupported(tables, ignore: Sequence[str], file: str) -> list[str]:
    ignored = []
    for name, table in tables.items():
        if name in SIMULATION_ONLY or (name in OPTIONAL and name in ignore
                                       and table.values.size):
            ignored.append(name)
        elif name in UNSUPPORTED and table.values.size:
            if name in ignore:
                ignored.append(name)
                continue
            raise CaseFileError(file, table.row_line(0),
                                f"{name} row 1: {UNSUPPORTED[name]} are not supported; "
                                f"remove the table or list it in overrides.ignore_tables to "
                                "drop it")
    return ignored


def _line_labels(line) -> tuple[str, ...]:
    seen: dict[tuple[int, int], int] = {}
    labels = []
    for f, t in zip(line["from_bus"].astype(int), line["to_bus"].astype(int)):
        key = (min(f, t), max(f, t))
        seen[key] = seen.get(key, 0) + 1
        labels.append(f"{f}-{t}" if seen[key] == 1 else f"{f}-{t}/{seen[key]}")
    return tuple(labels)


def remove_lines(case_line: Mapping[str, np.ndarray], labels: Sequence[str],
                 out: Sequence[str], file: str) -> np.ndarray:
    """Mask of the lines in service after taking ``out`` out (``"8-9"``: every circuit between
    buses 8 and 9; ``"9-30/2"``: that circuit only; either bus order)."""
    keep = np.ones(len(labels), bool)
    f_bus, t_bus = case_line["from_bus"].astype(int), case_line["to_bus"].astype(int)
    for item in out:
        text = str(item).strip()
        circuit = None
        if "/" in text:
            text, circuit = text.split("/", 1)
        try:
            a, b = (int(v) for v in text.split("-"))
            circuit = None if circuit is None else int(circuit)
        except ValueError:
            raise ModelError(f"lines_out: {item!r} is not 'FROM-TO' or 'FROM-TO/CIRCUIT'") \
                from None
        hits = [k for k in range(len(labels)) if {f_bus[k], t_bus[k]} == {a, b}]
        if circuit is not None:
            hits = hits[circuit - 1:circuit] if 0 < circuit <= len(hits) else []
        if not hits:
            raise ModelError(f"{file}: lines_out: no line {item!r} (lines are named "
                             f"FROM-TO as in the line table, e.g. {labels[0]!r})")
        keep[hits] = False
    return keep


def load_case(file: str, overrides=None) -> PstCase:
    """Read ``file`` (see :func:`resolve_case_file`), apply ``overrides`` and check it.

    ``overrides`` has the fields of :class:`tcscframe_pst.params.Overrides` (tables
    ``exc_con``, ``pss_con``, ``load_con``, ``tcsc_con``; ``ignore_tables``); lines out,
    load scaling and load-model fractions are applied by the plant per operating point.
    """
    path = resolve_case_file(file)
    tables = read_case_file(path)
    file = str(path)
    get = (lambda key: getattr(overrides, key, None)) if overrides is not None else \
        (lambda key: None)
    ignore = tuple(get("ignore_tables") or ())
    ignored = _check_unsupported(tables, ignore, file)
    dropped = [name for name in OPTIONAL if name in ignore]
    for name in dropped:
        if get(name) is not None:
            raise ModelError(f"overrides.{name} is given and listed in "
                             "overrides.ignore_tables: give one of them")
    for required in ("bus", "line", "mac_con"):
        if required not in tables or not tables[required].values.size:
            raise CaseFileError(file, 1, f"the case has no {required!r} table")
    data = {}
    for name, spec in TABLES.items():
        table = None if name in dropped else _table(tables, name, get(name), file)
        if table is None or not table.values.size:
            data[name] = {c.field: np.zeros(0) for c in spec}
            continue
        data[name] = column_values(table, spec, name, file)
        data[name]["_row_lines"] = np.array([table.row_line(k) for k in
                                             range(table.values.shape[0])])
    case = PstCase(file=file, base_mva=100.0, bus=data["bus"], line=data["line"],
                   machine=data["mac_con"], exciter=data["exc_con"], pss=data["pss_con"],
                   load=data["load_con"], tcsc=data["tcsc_con"],
                   svc=data["svc_con"],
                   line_labels=_line_labels(data["line"]), ignored=tuple(ignored),
                   governor=data["tg_con"])
    _validate(case)
    _validate_topology(case)
    return case


def _validate_topology(case: PstCase) -> None:
    """Isolated buses and islands, named at the bus row of the first one (see
    :func:`tcscframe_pst.network.disconnected_buses`)."""
    from .network import describe_disconnected, disconnected_buses

    groups = disconnected_buses(case, np.ones(len(case.line_labels), bool))
    if groups:
        row = int(case.bus_index([groups[0][0]])[0])
        raise _row_error(case, "bus", case.bus, row, f"{describe_disconnected(groups)}; a "
                         "load flow needs every bus connected to the swing bus")


def _row_error(case: PstCase, table: str, block, row: int, message: str):
    lines = block.get("_row_lines")
    line = int(lines[row]) if lines is not None and len(lines) > row else 0
    if not line:  # the table came from the experiment's overrides, not from the file
        return ModelError(f"overrides.{table} row {row + 1}: {message}")
    return CaseFileError(case.file, line, f"{table} row {row + 1}: {message}")


def _validate(case: PstCase) -> None:
    bus, mac = case.bus, case.machine
    types = bus["type"].astype(int)
    for k, t in enumerate(types):
        if t not in (1, 2, 3):
            raise _row_error(case, "bus", bus, k, f"bus type {t} is not 1 (swing), 2 (PV) or "
                             "3 (PQ)")
    if np.count_nonzero(types == 1) != 1:
        raise CaseFileError(case.file, 1, f"the bus table has {np.count_nonzero(types == 1)} "
                            "swing buses (type 1); exactly one is supported")
    if len(set(bus["number"].astype(int))) != case.n_buses:
        raise CaseFileError(case.file, 1, "bus numbers must be distinct")
    for name, block, cols in (("line", case.line, ("from_bus", "to_bus")),
                              ("mac_con", mac, ("bus",)), ("load_con", case.load, ("bus",)),
                              ("tcsc_con", case.tcsc, ("from_bus", "to_bus")),
                              ("svc_con", case.svc, ("bus",))):
        known = set(bus["number"].astype(int))
        for col in cols:
            for k, number in enumerate(block[col].astype(int)):
                if number not in known:
                    raise _row_error(case, name, block, k, f"bus {number} is not in the bus "
                                     "table")
    for k in range(case.n_machines):
        if mac["base_mva"][k] <= 0 or mac["h"][k] <= 0 or mac["xd_t"][k] <= 0:
            raise _row_error(case, "mac_con", mac, k, "base MVA, H and x'd must be positive")
        if mac["xd_st"][k] > 0 and not (mac["xd"][k] > mac["xd_t"][k] > mac["xd_st"][k]
                                        > mac["xl"][k] >= 0):
            raise _row_error(case, "mac_con", mac, k, "subtransient model needs xd > x'd > "
                             "x''d > xl >= 0")
        if mac["xd_st"][k] > 0 and mac["td0_t"][k] <= 0 or \
                mac["xd_st"][k] > 0 and mac["td0_st"][k] <= 0:
            raise _row_error(case, "mac_con", mac, k, "subtransient model needs T'do and "
                             "T''do > 0")
        if mac["xd_st"][k] == 0 and mac["xd"][k] > 0 and mac["td0_t"][k] <= 0:
            raise _row_error(case, "mac_con", mac, k, "transient model needs T'do > 0")
    gen_of_machine = set(mac["number"].astype(int))
    if len(gen_of_machine) != case.n_machines:
        raise CaseFileError(case.file, 1, "machine numbers in mac_con must be distinct")
    exc = case.exciter
    for k, (kind, number) in enumerate(zip(exc["type"].astype(int), exc["machine"].astype(int))):
        if kind not in EXCITER_MODELS:
            raise _row_error(case, "exc_con", exc, k, f"exciter type {kind} is unknown")
        if kind not in SUPPORTED_EXCITERS:
            raise _row_error(case, "exc_con", exc, k, f"exciter type {kind} "
                             f"({EXCITER_MODELS[kind]}) is not supported")
        if number not in gen_of_machine:
            raise _row_error(case, "exc_con", exc, k, f"machine {number} is not in mac_con")
        if exc["ka"][k] == 0:
            raise _row_error(case, "exc_con", exc, k, "K_A = 0")
        if kind == 3 and exc["ta"][k] <= 0:
            raise _row_error(case, "exc_con", exc, k, "ST3 exciter needs T_A > 0")
        if kind in (1, 2) and exc["tf"][k] <= 0:
            raise _row_error(case, "exc_con", exc, k, "DC exciter needs T_F > 0")
    if len(set(exc["machine"].astype(int))) != len(exc["machine"]):
        raise CaseFileError(case.file, 1, "exc_con: one exciter per machine")
    pss = case.pss
    with_exciter = set(exc["machine"].astype(int))
    for k, (kind, number) in enumerate(zip(pss["type"].astype(int), pss["machine"].astype(int))):
        if kind not in (1, 2):
            raise _row_error(case, "pss_con", pss, k, f"PSS type {kind} is not 1 (speed) or 2 "
                             "(power)")
        if number not in with_exciter:
            raise _row_error(case, "pss_con", pss, k, f"machine {number} has no exciter")
        if pss["tw"][k] <= 0 or pss["t2"][k] <= 0:
            raise _row_error(case, "pss_con", pss, k, "T_w and the first lag T_2 must be > 0")
    _validate_governors(case, gen_of_machine)
    load = case.load
    for k in range(len(load["bus"])):
        p = load["p_power"][k] + load["p_current"][k]
        q = load["q_power"][k] + load["q_current"][k]
        if min(load["p_power"][k], load["p_current"][k], load["q_power"][k],
               load["q_current"][k]) < 0 or p > 1 + 1e-12 or q > 1 + 1e-12:
            raise _row_error(case, "load_con", load, k, "fractions must be >= 0 and sum to at "
                             "most 1 (the rest is constant impedance)")
    types_of = dict(zip(bus["number"].astype(int), types))
    for k in range(len(case.svc["number"])):
        if case.svc["t"][k] <= 0 or case.svc["gain"][k] <= 0:
            raise _row_error(case, "svc_con", case.svc, k, "gain and time constant must be > 0")
        if types_of[int(case.svc["bus"][k])] != 2:
            raise _row_error(case, "svc_con", case.svc, k, "the SVC bus must be a PV bus "
                             "(type 2) in the load flow, as PST requires")
    for k in range(len(case.tcsc["number"])):
        if case.tcsc["t"][k] <= 0:
            raise _row_error(case, "tcsc_con", case.tcsc, k, "time constant must be > 0")


def _validate_governors(case: PstCase, machines: set) -> None:
    tg = case.governor
    for k, (kind, number) in enumerate(zip(tg["type"].astype(int), tg["machine"].astype(int))):
        if kind not in GOVERNOR_MODELS:
            raise _row_error(case, "tg_con", tg, k, f"turbine model {kind} is unknown (1: tg, "
                             "2: tg_hydro)")
        if number not in machines:
            raise _row_error(case, "tg_con", tg, k, f"machine {number} is not in mac_con")
    if len(set(tg["machine"].astype(int))) != len(tg["machine"]):
        raise CaseFileError(case.file, 1, "tg_con: one turbine-governor per machine")
