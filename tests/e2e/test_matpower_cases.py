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
