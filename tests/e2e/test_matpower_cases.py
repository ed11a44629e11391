"""The MATPOWER cases end to end (``tcscframe run``) to their documented outcome."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tcscframe.cli import main
from support.results import read_result

CASES = Path(__file__).resolve().parents[2] / "cases"


def test_39_bus_matpower_open_loop_case(tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(CASES / "matpower-39bus-open-loop.yaml"), "--out", str(out)]) == 0
    result = read_result(out)
    assert result["design_model"]["n_states"] == 19        # 9 relative angles, 10 speeds
    for point in ("base", "load-10%"):
        modes = result["operating_points"][point]["open_loop"]["modes"]
        assert len(modes) == 9                              # ten machines, nine swing modes
        assert min(m["frequency_hz"] for m in modes) == pytest.approx(0.53, abs=0.015)
        assert all(0.01 < m["damping_ratio"] < 0.02 for m in modes)
        assert all(0.99 <= m["frequency_hz"] <= 1.54 for m in modes
                   if m["frequency_hz"] > 0.6)


def test_14_bus_psse_open_loop_case(tmp_path):
    """The RAW file without dynamics data: four swing modes of the classical machines with the
    default data on each unit's MBASE."""
    out = tmp_path / "out"
    assert main(["run", str(CASES / "psse-14bus-open-loop.yaml"), "--out", str(out)]) == 0
    result = read_result(out)
    assert result["design_model"]["n_states"] == 9           # 4 relative angles, 5 speeds
    for point in ("base", "load+10%"):
        modes = result["operating_points"][point]["open_loop"]["modes"]
        assert len(modes) == 4
        assert all(1.33 < m["frequency_hz"] < 1.85 and 0.008 < m["damping_ratio"] < 0.013
                   for m in modes)


def test_kundur_psse_open_loop_case(tmp_path):
    """Kundur's system from the shipped RAW + DYR pair (GENROU, constant field): the modes the
    case file documents, equal to the kundur-two-area plant's (tests/plugins/test_psse_plant.py)."""
    out = tmp_path / "out"
    assert main(["run", str(CASES / "psse-kundur-open-loop.yaml"), "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert result["design_model"]["n_states"] == 23          # 4 x 6 less G3's angle
    expected = {"base": [(0.543, 0.036), (1.083, 0.089), (1.119, 0.087)],
                "line-8-9-out": [(0.418, 0.050), (1.079, 0.091), (1.113, 0.089)]}
    for point, modes in expected.items():
        found = sorted((m["frequency_hz"], m["damping_ratio"])
                       for m in result["operating_points"][point]["open_loop"]["modes"])
        assert len(found) == 3
        for (f, zeta), (f0, zeta0) in zip(found, modes):
            assert f == pytest.approx(f0, abs=0.001) and zeta == pytest.approx(zeta0, abs=0.001)
        # the slow real mode of constant field voltage: unstable open loop
        assert result["operating_points"][point]["open_loop"]["min_damping_ratio"] == -1.0
    # machines' areas from the RAW bus areas: area 1 against area 2 at 0.54 Hz
    kinds = sorted((m["frequency_hz"], m["kind"])
                   for m in result["operating_points"]["base"]["open_loop"]["modes"])
    assert [k for _, k in kinds] == ["inter-area", "local-area1", "local-area2"]


def test_psse_kundur_facts_open_loop_case(tmp_path):
    """Kundur's system with an SVC (CSVGN1 at bus 8) and a TCSC (facts: on 7-8/1) from the
    shipped RAW + DYR pair: the modes and states the case file documents; the devices'
    own models are checked in tests/plugins/test_psse_facts.py."""
    out = tmp_path / "out"
    assert main(["run", str(CASES / "psse-kundur-facts-open-loop.yaml"), "--out",
                 str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert result["design_model"]["n_states"] == 26
    expected = {"base": [(0.581, 0.037), (1.086, 0.086), (1.122, 0.084)],
                "line-8-9-out": [(0.523, 0.027), (1.085, 0.086), (1.118, 0.086)]}
    for point, modes in expected.items():
        found = sorted((m["frequency_hz"], m["damping_ratio"])
                       for m in result["operating_points"][point]["open_loop"]["modes"])
        assert len(found) == 3
        for (f, zeta), (f0, zeta0) in zip(found, modes):
            assert f == pytest.approx(f0, abs=0.001) and zeta == pytest.approx(zeta0, abs=0.001)
        assert result["operating_points"][point]["open_loop"]["min_damping_ratio"] == -1.0
