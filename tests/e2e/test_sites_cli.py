"""``tcscframe sites`` and the siting stage on the 68-bus PST case
(cases/pst-68bus-open-loop.yaml): every generator's exciter reference with its own speed."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import yaml

from tcscframe import api
from tcscframe.analysis.siting import rank_sites
from tcscframe.cli import main
from support.results import read_result

CASE = "cases/pst-68bus-open-loop.yaml"


def _case_plant():
    case = yaml.safe_load(open(CASE))
    return api.plant(case["plant"]["name"], **case["plant"]["parameters"])


def test_the_68_bus_residues_equal_the_transfer_function_limit():
    """The residue of every exciter site, from one linearisation with all nine exciters and
    sixteen speeds, equals ``lim (s - lambda) G(s)`` of a separate linearisation with that
    site's signals only, ``G(s) = C (sI - A)^-1 B`` evaluated at ``lambda + eps`` (a second
    method: no eigenvector)."""
    plant = _case_plant()
    inputs, outputs = plant.candidate_signals()
    assert inputs == tuple(f"G{k}.Vref" for k in range(1, 10))
    assert outputs == tuple(f"G{k}.omega" for k in range(1, 17))
    _eq, model = api.linearise(plant.with_signals(inputs, outputs), "base")
    result = rank_sites([model], max_damping=0.05)
    assert len(result.modes) >= 4
    for site in ("G9", "G4", "G1"):
        _eq, own = api.linearise(plant.with_signals([f"{site}.Vref"], [f"{site}.omega"]),
                                 "base")
        A, b, c = own.A, own.B[:, 0], own.C[0]
        for mode in result.modes:
            lam = mode.eigenvalues[0]
            limit = []
            for eps in (1e-6, 5e-7):
                s = lam + eps * abs(lam)
                limit.append(eps * abs(lam) * c @ np.linalg.solve(s * np.eye(len(A)) - A, b))
            extrapolated = 2 * limit[1] - limit[0]          # Richardson: O(eps^2)
            measure = next(m for m in result.ranking(mode.label) if m.input == f"{site}.Vref")
            assert measure.residue == pytest.approx(abs(extrapolated), rel=1e-5), \
                (site, mode.label)


def test_sites_command_ranks_every_exciter_for_the_four_inter_area_modes(tmp_path, capsys):
    out = tmp_path / "new-folder" / "sites.json"
    assert main(["sites", CASE, "--kind", "inter-area", "--band", "0.3", "0.9",
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "proposed sites" in printed
    result = json.loads(out.read_text())
    assert result["points"] == ["all-lines", "line-8-9-out"]
    hz = [m["frequency_hz"] for m in result["modes"]]
    assert len(hz) == 4 and all(0.35 < f < 0.8 for f in hz)
    assert len(result["measures"]) == 4 * 9             # every mode, every exciter site
    assert all(m["output"] == m["input"].replace("Vref", "omega")
               for m in result["measures"])
    # every mode is either reached by a proposed site or listed as reached by none
    proposed = {(p["input"], p["output"]) for p in result["proposed"]}
    for mode in result["modes"]:
        best = max(m["joint"] for m in result["measures"] if m["mode"] == mode["label"])
        reached = [m for m in result["measures"] if m["mode"] == mode["label"]
                   and (m["input"], m["output"]) in proposed and m["joint"] >= 0.5 * best]
        assert reached or mode["label"] in result["unreachable"]
    table = tmp_path / "sites.csv"
    assert main(["sites", CASE, "--kind", "inter-area", "--band", "0.3", "0.9",
                 "--out", str(table)]) == 0
    rows = list(csv.DictReader(table.open()))
    assert len(rows) == 36 and rows[0]["mode"] == result["modes"][0]["label"]


def test_sites_refuses_an_unknown_signal_in_one_line(capsys):
    assert main(["sites", CASE, "--inputs", "G12.Vref"]) != 0
    err = capsys.readouterr().err
    assert "G12.Vref" in err and "no exciter" in err and "Traceback" not in err


def test_an_experiment_with_a_siting_section_reports_its_table(write_yaml, tmp_path):
    """The Kundur plant (its own TCSC input and output: no ``with_signals``) at two load
    levels: the siting table in result.json and in the report, the inter-area mode reached."""
    path = write_yaml("""
        name: kundur-siting
        plant: {name: kundur-two-area, parameters: {variant: full}}
        lineariser: {name: analytic}
        operating_points:
          - name: base
          - name: case-2
            parameters: {loads: {L7: {p: 1.1, q: 1.1}, L9: {p: 1.1, q: 1.1}}}
        uncertainty: {name: polytope}
        siting: {pairing: all, kind: inter-area, top: 3}
        """)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 0
    result = read_result(out)
    siting = result["siting"]
    assert siting["points"] == ["base", "case-2"]
    assert [m["kind"] for m in siting["modes"]] == ["inter-area"]
    assert siting["proposed"] and not siting["unreachable"]
    assert "siting" in result["timings_s"]
    report = (out / "report.md").read_text()
    assert "Siting: candidate actuators and signals" in report
    assert siting["modes"][0]["label"] in report
    assert result["figures"]["siting"] == "siting.png" and (out / "siting.png").stat().st_size
    assert "siting.png" in report


def test_siting_needs_a_plant(write_yaml):
    from tcscframe.errors import ConfigurationError
    from tcscframe.schema import load_experiment

    path = write_yaml("""
        name: no-plant
        uncertainty: {name: polytope}
        siting: {}
        """)
    with pytest.raises(ConfigurationError, match="'siting' needs a 'plant'"):
        load_experiment(path)


def test_sites_takes_what_it_is_not_given_from_the_siting_section(write_yaml, capsys):
    """The Kundur plant's TCSC input and tie-line output share no device name: local pairing
    is refused in one line; the experiment's ``siting: {pairing: all}`` makes it work."""
    body = """
        name: kundur-siting
        plant: {name: kundur-two-area, parameters: {variant: full}}
        lineariser: {name: analytic}
        operating_points: [{name: base}]
        uncertainty: {name: polytope}
        """
    bare = write_yaml(body, "bare.yaml")
    assert main(["sites", str(bare), "--kind", "inter-area"]) != 0
    assert "pairing 'local'" in capsys.readouterr().err
    section = "        siting: {pairing: all, kind: inter-area, top: 1}\n"
    sited = write_yaml(body.rstrip(" ") + section, "sited.yaml")
    assert main(["sites", str(sited)]) == 0
    out = capsys.readouterr().out
    assert "inter-area" in out and "proposed sites" in out
    assert main(["sites", str(bare), "--kind", "inter-area", "--pairing", "all"]) == 0
