"""Write a PST case (its ``bus``, ``line`` and ``mac_con`` tables) as PSS/E RAW v33 + DYR.

Usage: ``python tools/pst_to_psse.py CASE FOLDER [--typical-subtransient]`` writes
``FOLDER/CASE.raw`` and ``FOLDER/CASE.dyr`` (``CASE`` a PST case of the pst-case plant:
``data16m``, ``datane``...). Buses keep their numbers (all at 230 kV; PST's data is per unit),
PST bus types 1, 2, 3 become IDE 3, 2, 1; loads are PL + jQL, shunts fixed shunts; a line with
an off-nominal tap or a phase shift is a two-winding transformer (CW = CZ = CM = 1, WINDV1 the
tap, ANG1 minus PST's phase, which PST applies as ``exp(-j phase)/tap``), its charging added to
its end buses as shunts (exact only for PST cases whose tapped lines have no charging, such as
``data16m`` and ``datane``); every other line a branch. Each machine is a generator
(``MBASE`` its base, ``ZSORCE = ra + j x''d``) with a GENROU record of its mac_con data in the
PSS/E order (T'do, T''do, T'qo, T''qo, H, D = d0 + d1, Xd, Xq, X'd, X'q, X''d, Xl, S(1.0),
S(1.2)). PST's machines are mac_sub (GENROU's equations: docs/grids.md) when x''d > 0;
``--typical-subtransient`` gives transient-only data (mac_tra cases such as ``datane``)
typical subtransient values, ``X''d = Xl + 0.7 (X'd - Xl)``, ``T''do = 0.03 s``,
``T''qo = 0.05 s``. Exciters, stabilisers, load models and every other table are not written.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def pst_to_psse(name: str, folder: Path, typical_subtransient: bool = False):
    """RAW v33 + DYR (GENROU) of a PST case (bus, line, mac_con tables)."""
    from tcscframe_pst.case import load_case
    from tcscframe_pst.params import Overrides

    case = load_case(name, Overrides(ignore_tables=["tg_con", "lmod_con", "rlmod_con",
                                                    "exc_con", "pss_con"]))
    bus, line, mac = case.bus, case.line, case.machine
    ide = {1: 3, 2: 2, 3: 1}
    rows = ["0, 100.0, 33, 0, 1, 60.00 / PSS/E RAW v33 written by tools/pst_to_psse.py",
            f"PST CASE {name.upper()} (BUS, LINE, MAC_CON TABLES)", "MIT LICENCE, SEE README.md"]
    shunt = {int(n): complex(g, b) for n, g, b in zip(bus["number"], bus["g_shunt"],
                                                       bus["b_shunt"])}
    transformer = (line["tap"] != 0) & (line["tap"] != 1) | (line["phase"] != 0)
    for k in np.flatnonzero(transformer):       # a transformer's charging to its end buses
        for end in (line["from_bus"][k], line["to_bus"][k]):
            shunt[int(end)] += 0.5j * line["b"][k]
    for k, n in enumerate(bus["number"]):
        rows.append(f"{int(n)}, 'B{int(n)}', 230.0, {ide[int(bus['type'][k])]}, 1, 1, 1, "
                    f"{bus['voltage'][k]:.12g}, {bus['angle'][k]:.12g}")
    rows.append("0 / END OF BUS DATA, BEGIN LOAD DATA")
    for k, n in enumerate(bus["number"]):
        if bus["p_load"][k] or bus["q_load"][k]:
            rows.append(f"{int(n)}, '1', 1, 1, 1, {100 * bus['p_load'][k]:.12g}, "
                        f"{100 * bus['q_load'][k]:.12g}, 0, 0, 0, 0, 1, 1, 0")
    rows.append("0 / END OF LOAD DATA, BEGIN FIXED SHUNT DATA")
    for n, y in shunt.items():
        if y:
            rows.append(f"{n}, '1', 1, {100 * y.real:.12g}, {100 * y.imag:.12g}")
    rows.append("0 / END OF FIXED SHUNT DATA, BEGIN GENERATOR DATA")
    row_of = {int(n): k for k, n in enumerate(bus["number"])}
    dyr = []
    for k, n in enumerate(mac["bus"]):
        b = row_of[int(n)]
        xl, xdt = mac["xl"][k], mac["xd_t"][k]
        xds = mac["xd_st"][k] if not typical_subtransient else xl + 0.7 * (xdt - xl)
        rows.append(f"{int(n)}, '1', {100 * bus['p_gen'][b]:.12g}, {100 * bus['q_gen'][b]:.12g}, "
                    f"9999, -9999, {bus['voltage'][b]:.12g}, 0, {mac['base_mva'][k]:.12g}, "
                    f"{mac['ra'][k]:.12g}, {xds:.12g}, 0, 0, 1, 1, 100, 9999, -9999, 1, 1")
        tds = mac["td0_st"][k] if not typical_subtransient else 0.03
        tqs = mac["tq0_st"][k] if not typical_subtransient else 0.05
        xqt = mac["xq_t"][k]
        values = [mac["td0_t"][k], tds, mac["tq0_t"][k], tqs, mac["h"][k],
                  mac["d0"][k] + mac["d1"][k], mac["xd"][k], mac["xq"][k], xdt, xqt, xds, xl,
                  mac["s10"][k], mac["s12"][k]]
        dyr.append(f"{int(n)} 'GENROU' 1 " + " ".join(f"{v:.12g}" for v in values) + " /")
    rows.append("0 / END OF GENERATOR DATA, BEGIN BRANCH DATA")
    for k in np.flatnonzero(~transformer):
        rows.append(f"{int(line['from_bus'][k])}, {int(line['to_bus'][k])}, '{k + 1}', "
                    f"{line['r'][k]:.12g}, {line['x'][k]:.12g}, {line['b'][k]:.12g}, "
                    "0, 0, 0, 0, 0, 0, 0, 1, 1, 0, 1, 1")
    rows.append("0 / END OF BRANCH DATA, BEGIN TRANSFORMER DATA")
    for k in np.flatnonzero(transformer):
        rows += [f"{int(line['from_bus'][k])}, {int(line['to_bus'][k])}, 0, '{k + 1}', 1, 1, "
                 "1, 0, 0, 2, 'T', 1, 1, 1",
                 f"{line['r'][k]:.12g}, {line['x'][k]:.12g}, 100.0",
                 f"{line['tap'][k] or 1.0:.12g}, 0, {-line['phase'][k]:.12g}, 0, 0, 0, 0, 0, 1.1, "
                 "0.9, 1.1, 0.9, 33, 0, 0, 0", "1.0, 0"]
    rows += ["0 / END OF TRANSFORMER DATA, BEGIN AREA DATA", "0 / END OF AREA DATA"]
    rows += ["0"] * 12 + ["Q"]
    folder.mkdir(parents=True, exist_ok=True)
    raw, dyr_path = folder / f"{name}.raw", folder / f"{name}.dyr"
    raw.write_text("\n".join(rows) + "\n")
    dyr_path.write_text("\n".join(dyr) + "\n")
    return raw, dyr_path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case")
    parser.add_argument("folder", type=Path)
    parser.add_argument("--typical-subtransient", action="store_true")
    args = parser.parse_args(argv)
    for path in pst_to_psse(args.case, args.folder, args.typical_subtransient):
        print(path)


if __name__ == "__main__":
    main()
