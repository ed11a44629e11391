"""The column mapping of every PST table tcscframe reads (1-based column numbers, as in the
comments of PST's case files and in PST's model files ``loadflow.m``, ``y_sparse.m``,
``mac_sub.m``, ``mac_tra.m``, ``mac_em.m``, ``smpexc.m``, ``exc_dc12.m``, ``pss.m``,
``nc_load.m``, ``tcsc.m``, ``svc.m``, ``tg.m``, ``tg_hydro.m``).

Each table is a tuple of :class:`Column`: ``(number, field, meaning, default when the column is
absent)``; a default of ``None`` marks a required column. Columns not listed are ignored (and
``docs/pst-cases.md`` lists which).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Column:
    number: int          # 1-based, as in PST's comments
    field: str
    meaning: str
    default: float | None = None


BUS = (
    Column(1, "number", "bus number (any positive integer; used as label)"),
    Column(2, "voltage", "voltage magnitude, pu (set point of swing and PV buses; start value)"),
    Column(3, "angle", "voltage angle, degrees (set point of the swing bus; start value)"),
    Column(4, "p_gen", "generation P, pu on the system base (100 MVA)"),
    Column(5, "q_gen", "generation Q, pu (start value; solved at swing and PV buses)"),
    Column(6, "p_load", "load P, pu"),
    Column(7, "q_load", "load Q, pu"),
    Column(8, "g_shunt", "shunt conductance, pu"),
    Column(9, "b_shunt", "shunt susceptance, pu (capacitive positive)"),
    Column(10, "type", "1 swing, 2 generator (PV), 3 load (PQ)"),
    Column(11, "q_max", "generator Q upper limit, pu (used when q_limits is on)", 0.0),
    Column(12, "q_min", "generator Q lower limit, pu (used when q_limits is on)", 0.0),
)

LINE = (
    Column(1, "from_bus", "from bus number"),
    Column(2, "to_bus", "to bus number"),
    Column(3, "r", "series resistance, pu"),
    Column(4, "x", "series reactance, pu"),
    Column(5, "b", "total line charging susceptance, pu (half at each end)"),
    Column(6, "tap", "off-nominal tap ratio at the from end; 0 means 1", 0.0),
    Column(7, "phase", "phase shift, degrees (PST's sign: from-end factor exp(-j phase)/tap)",
           0.0),
)

MACHINE = (
    Column(1, "number", "machine number (exc_con, pss_con refer to it)"),
    Column(2, "bus", "bus number"),
    Column(3, "base_mva", "machine base, MVA"),
    Column(4, "xl", "leakage reactance, pu on the machine base", 0.0),
    Column(5, "ra", "armature resistance, pu", 0.0),
    Column(6, "xd", "d-axis synchronous reactance, pu (0: classical model, mac_em)", 0.0),
    Column(7, "xd_t", "d-axis transient reactance x'd, pu"),
    Column(8, "xd_st", "d-axis subtransient reactance x''d, pu (0: transient model, "
           "mac_tra)", 0.0),
    Column(9, "td0_t", "d-axis open-circuit transient time constant T'do, s", 0.0),
    Column(10, "td0_st", "d-axis open-circuit subtransient time constant T''do, s", 0.0),
    Column(11, "xq", "q-axis synchronous reactance, pu", 0.0),
    Column(12, "xq_t", "q-axis transient reactance x'q, pu", 0.0),
    Column(13, "xq_st", "q-axis subtransient reactance x''q, pu (PST sets it to x''d)", 0.0),
    Column(14, "tq0_t", "q-axis open-circuit transient time constant T'qo, s (0: 999)", 0.0),
    Column(15, "tq0_st", "q-axis open-circuit subtransient time constant T''qo, s (0: 999)",
           0.0),
    Column(16, "h", "inertia constant H, s on the machine base"),
    Column(17, "d0", "damping coefficient d_o, pu torque per pu speed", 0.0),
    Column(18, "d1", "damping coefficient d_1, pu (against system frequency = 1)", 0.0),
    Column(20, "s10", "saturation factor S(1.0)", 0.0),
    Column(21, "s12", "saturation factor S(1.2)", 0.0),
    Column(22, "p_share", "share of the bus's generation P taken by this machine", 1.0),
    Column(23, "q_share", "share of the bus's generation Q taken by this machine", 1.0),
)

EXCITER = (
    Column(1, "type", "0 simple (smpexc), 1 DC1, 2 DC2 (exc_dc12), 3 ST3 (exc_st3)"),
    Column(2, "machine", "machine number"),
    Column(3, "tr", "transducer time constant T_R, s", 0.0),
    Column(4, "ka", "regulator gain K_A", 0.0),
    Column(5, "ta", "regulator time constant T_A, s", 0.0),
    Column(6, "tb", "lead-lag denominator T_B, s", 0.0),
    Column(7, "tc", "lead-lag numerator T_C, s", 0.0),
    Column(8, "vr_max", "regulator output (smpexc: Efd) upper limit, pu", 0.0),
    Column(9, "vr_min", "regulator output (smpexc: Efd) lower limit, pu", 0.0),
    Column(10, "ke", "DC: exciter constant K_E (0: computed so that V_R starts at 0)", 0.0),
    Column(11, "te", "DC: exciter time constant T_E, s", 0.0),
    Column(12, "e1", "DC: E_1, pu", 0.0),
    Column(13, "se1", "DC: S_E(E_1) (A_sat when E_2 = 0)", 0.0),
    Column(14, "e2", "DC: E_2, pu", 0.0),
    Column(15, "se2", "DC: S_E(E_2) (B_sat when E_2 = 0)", 0.0),
    Column(16, "kf", "DC: rate-feedback gain K_F", 0.0),
    Column(17, "tf", "DC: rate-feedback time constant T_F, s", 0.0),
)

#: exc_st3 reads columns 10-20 with other meanings (PST exc_st3.m); 8, 9 are V_Rmax/min.
EXCITER_ST3 = (
    Column(12, "kj", "ST3: first-stage regulator gain K_J", 0.0),
    Column(13, "kp", "ST3: potential circuit gain K_P", 0.0),
    Column(14, "theta_p", "ST3: potential circuit phase angle theta_P, degrees", 0.0),
    Column(15, "ki", "ST3: current circuit gain K_I", 0.0),
    Column(16, "xl_st3", "ST3: potential source reactance X_L, pu", 0.0),
    Column(17, "kc", "ST3: rectifier loading factor K_C", 0.0),
    Column(18, "efd_max", "ST3: maximum field voltage E_fdmax, pu", 0.0),
    Column(19, "kg", "ST3: inner loop feedback constant K_G", 0.0),
    Column(20, "vg_max", "ST3: maximum inner loop voltage feedback V_Gmax, pu", 0.0),
)

PSS = (
    Column(1, "type", "1 speed input, 2 electrical power input"),
    Column(2, "machine", "machine number"),
    Column(3, "gain_tw", "gain times washout time constant, K T_w"),
    Column(4, "tw", "washout time constant T_w, s"),
    Column(5, "t1", "first lead time constant, s"),
    Column(6, "t2", "first lag time constant, s"),
    Column(7, "t3", "second lead time constant, s", 0.0),
    Column(8, "t4", "second lag time constant, s (0: no second stage)", 0.0),
    Column(9, "max", "output upper limit, pu", 0.0),
    Column(10, "min", "output lower limit, pu", 0.0),
)

GOVERNOR = (
    Column(1, "type", "turbine model: 1 tg (governor, servo, reheat), 2 tg_hydro"),
    Column(2, "machine", "machine number"),
    Column(3, "speed_setpoint", "speed set point w_f, pu"),
    Column(4, "gain", "steady-state gain 1/R, pu power per pu speed (R the droop)"),
    Column(5, "t_max", "maximum power order T_max, pu on the machine base"),
    Column(6, "ts", "servo time constant T_s, s"),
    Column(7, "tc", "governor time constant T_c, s"),
    Column(8, "t3", "transient gain time constant T_3, s"),
    Column(9, "t4", "HP section time constant T_4, s"),
    Column(10, "t5", "reheater time constant T_5, s"),
)

#: tg_hydro reads columns 4-13 with other meanings (PST tg_hydro.m).
GOVERNOR_HYDRO = (
    Column(4, "rp", "hydro: permanent droop R_p, pu", 0.0),
    Column(5, "rt", "hydro: transient droop R_t, pu", 0.0),
    Column(6, "t_max_hydro", "hydro: maximum gate (power order) T_max, pu on the machine base",
           0.0),
    Column(7, "rate_max", "hydro: maximum gate rate, pu/s", 0.0),
    Column(8, "rate_min", "hydro: minimum gate rate, pu/s", 0.0),
    Column(9, "ts_hydro", "hydro: servo (pilot) time constant T_s, s", 0.0),
    Column(10, "ks", "hydro: servo gain K_s", 0.0),
    Column(11, "tg", "hydro: gate servo time constant T_g, s", 0.0),
    Column(12, "tr", "hydro: reset (transient droop) time constant T_r, s", 0.0),
    Column(13, "tw", "hydro: water starting time T_w, s", 0.0),
)

LOAD = (
    Column(1, "bus", "bus number"),
    Column(2, "p_power", "share of the bus's load P that is constant power"),
    Column(3, "q_power", "share of the bus's load Q that is constant power"),
    Column(4, "p_current", "share of the bus's load P that is constant current"),
    Column(5, "q_current", "share of the bus's load Q that is constant current"),
)

TCSC = (
    Column(1, "number", "TCSC number"),
    Column(2, "from_bus", "from bus number"),
    Column(3, "to_bus", "to bus number"),
    Column(4, "gain", "regulator gain K"),
    Column(5, "t", "regulator time constant, s"),
    Column(6, "b_max", "susceptance upper limit, pu"),
    Column(7, "b_min", "susceptance lower limit, pu"),
)

SVC = (
    Column(1, "number", "SVC number"),
    Column(2, "bus", "bus number (a PV bus in the load flow: its Q is the SVC's)"),
    Column(3, "base_mva", "SVC base, MVA"),
    Column(4, "b_max", "susceptance upper limit, pu on the SVC base"),
    Column(5, "b_min", "susceptance lower limit, pu on the SVC base"),
    Column(6, "gain", "regulator gain K"),
    Column(7, "t", "regulator time constant T, s"),
    Column(8, "tc", "lead-lag numerator time constant, s", 0.0),
    Column(9, "tb", "lead-lag denominator time constant, s (0: no lead-lag)", 0.0),
)

TABLES = {"bus": BUS, "line": LINE, "mac_con": MACHINE, "exc_con": EXCITER + EXCITER_ST3,
          "pss_con": PSS, "tg_con": GOVERNOR + GOVERNOR_HYDRO,
          "load_con": LOAD, "tcsc_con": TCSC, "svc_con": SVC}

#: Tables that only steer PST's time simulation or plotting: read, then ignored.
SIMULATION_ONLY = ("sw_con",)
#: Tables of models tcscframe implements that a case may still drop by listing them in
#: ``ignore_tables`` (the equilibrium report then says so).
OPTIONAL = ("tg_con",)
#: Tables of models tcscframe does not implement: an error when non-empty, unless listed in
#: ``ignore_tables`` (then they are dropped and the equilibrium report says so).
UNSUPPORTED = {
    "ind_con": "induction motors (mac_ind.m)",
    "igen_con": "induction generators (mac_igen.m)",
    "mld_con": "motor loads (mac_ind.m)",
    "lmod_con": "active load modulation (lmod.m)",
    "rlmod_con": "reactive load modulation (rlmod.m)",
    "dcsp_con": "HVDC (dc_cont.m)", "dcl_con": "HVDC lines", "dcc_con": "HVDC converters",
    "ibus_con": "infinite buses in PST's small-signal builder (svm_mgen.m)",
    "pwrmod_con": "power modulation (pwrmod)", "ess_con": "energy storage (PSTess)",
}


def column_values(table, spec, name: str, file: str):
    """``{field: array}`` for the columns of ``spec`` (defaults filling absent columns).

    Raises
    ------
    tcscframe_pst.reader.CaseFileError
        When a required column is missing (naming the table and its line).
    """
    import numpy as np

    from .reader import CaseFileError

    values = table.values
    rows = values.shape[0]
    out = {}
    for col in spec:
        if values.shape[1] >= col.number:
            out[col.field] = values[:, col.number - 1].copy()
        elif col.default is not None or rows == 0:
            out[col.field] = np.full(rows, col.default if col.default is not None else 0.0)
        else:
            raise CaseFileError(file, table.line, f"{name} has {values.shape[1]} columns; "
                                f"column {col.number} ({col.meaning}) is required")
    return out
