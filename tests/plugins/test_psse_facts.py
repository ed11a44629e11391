"""FACTS devices in the psse-case plant: a TCSC from the ``facts:`` parameter gives the
kundur-two-area plugin's own TCSC model (its eigenvalues and its transfer function, an
independent implementation); an SVC from a CSVGN1 record linearises as central differences of
the plant say and, with a vanishing gain, as the same network with a fixed shunt of its
susceptance; bad FACTS data are one-line errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tcscframe.errors import ModelError
from tcscframe.registry import get_registry
from tcscframe.types import OperatingPoint

CASES = Path(__file__).parents[2] / "plugins" / "tcscframe_matpower" / "cases"
RAW = (CASES / "kundur-two-area.raw").read_text()
DYR = (CASES / "kundur-two-area.dyr").read_text()
#: A generator record at bus 8 holding the SVC in the load flow: PG = 0, Q in [-100, 300]
#: Mvar, VS = 1.0, MBASE = 300 MVA (the reactor rating), ZX = 9999 (no machine impedance).
SVC_GEN = "8, '1', 0.0, 0.0, 300.0, -100.0, 1.0, 0, 300.0, 0.0, 9999.0, 0, 0, 1, 1, 100, 0.0, " \
          "0.0, 1, 1\n"
SVC_DYR = "8 'CSVGN1' 1  {k} 0.0 0.0 0.05 0.0 0.02 0.0 1.0 0.0 200.0 /\n"


def _plant(**parameters):
    return get_registry().create("plant", "psse-case", parameters)


def _linear(plant, lineariser="analytic", op=None):
    op = op or OperatingPoint("base")
    return get_registry().create("lineariser", lineariser).linearise(
        plant, plant.equilibrium(op))


def _single_tie(tmp_path):
    """Kundur's RAW file with the 7-8 double circuit as one branch (the kundur-two-area
    plugin's corridor: 0.0055 + j0.055 pu, charging 0.385 pu)."""
    raw = RAW.replace("7, 8, '1', 0.011, 0.11, 0.1925,", "7, 8, '1', 0.0055, 0.055, 0.385,")
    raw = raw.replace("7, 8, '2', 0.011, 0.11, 0.1925, 0, 0, 0, 0, 0, 0, 0, 1, 1, 110.0, 1, "
                      "1\n", "")
    path = tmp_path / "tie.raw"
    path.write_text(raw)
    return str(path)


def _with_svc(tmp_path, gain):
    raw = RAW.replace("8, 'B8', 230.0, 1,", "8, 'B8', 230.0, 2,").replace(
        "0 / END OF GENERATOR DATA", SVC_GEN + "0 / END OF GENERATOR DATA")
    (tmp_path / "svc.raw").write_text(raw)
    (tmp_path / "svc.dyr").write_text(DYR + SVC_DYR.format(k=gain))
    return {"raw": str(tmp_path / "svc.raw"), "dyr": str(tmp_path / "svc.dyr")}


def _match(ours, theirs):
    distance = np.abs(ours[:, None] - theirs[None, :]) / np.abs(theirs[None, :])
    return max(distance.min(axis=1).max(), distance.min(axis=0).max())


def test_a_tcsc_gives_the_kundur_plugins_tcsc(tmp_path):
    """The kundur-two-area plugin writes its TCSC (T X' = Xref + Xsup - X in series with the
    7-8 corridor, 40 % compensation: X = 0.044 pu) in its own residuals; the library's TCSC
    block on the same corridor must give its 24 eigenvalues and its transfer function from
    the reactance set point to the power through the TCSC (the plugin's Ptie) to the load
    flows' tolerance (1e-9 relative; 4e-13 measured)."""
    plant = _plant(raw=_single_tie(tmp_path), dyr="kundur-two-area.dyr",
                   facts={"TCSC1": {"branch": "7-8", "reactance": 0.044,
                                    "time_constant": 0.01}},
                   inputs=["TCSC1.Xref"], outputs=["TCSC1.P", "TCSC1.X"])
    eq = plant.equilibrium(OperatingPoint("base"))
    assert eq.y[0] * 100 == pytest.approx(401.1, abs=0.05)       # the paper's 401 MW
    assert eq.y[1] == 0.044
    ours = _linear(plant)
    kundur = get_registry().create("plant", "kundur-two-area", {
        "variant": "full", "field_voltage": "constant", "washout": False,
        "tcsc_compensation": 0.4, "reference_machine": "G3"})
    theirs = _linear(kundur)
    assert ours.A.shape == theirs.A.shape == (24, 24)
    assert _match(np.linalg.eigvals(ours.A), np.linalg.eigvals(theirs.A)) < 1e-9
    for omega in (0.5, 3.6, 20.0):
        s = 1j * omega
        g_ours = (ours.C[0] @ np.linalg.solve(s * np.eye(24) - ours.A, ours.B[:, 0])
                  + ours.D[0, 0])
        g_theirs = (theirs.C[0] @ np.linalg.solve(s * np.eye(24) - theirs.A, theirs.B[:, 0])
                    + theirs.D[0, 0])
        assert g_ours == pytest.approx(g_theirs, rel=1e-8)


def test_tcsc_jacobians_and_limits(tmp_path):
    plant = _plant(raw="kundur-two-area.raw", dyr="kundur-two-area.dyr",
                   facts={"TCSC1": {"branch": "7-8/1", "reactance": 0.02,
                                    "limits": [0.0, 0.05]}},
                   inputs=["TCSC1.Xref", "G1.Efd"], outputs=["TCSC1.P", "line8-9.P"])
    op = OperatingPoint("x", {"load_scale": 1.02})
    analytic, numeric = _linear(plant, op=op), _linear(plant, "central-difference", op)
    for name in "ABCD":
        a, n = getattr(analytic, name), getattr(numeric, name)
        assert np.max(np.abs(a - n)) < 1e-6 * max(1.0, np.max(np.abs(n))), name
    assert "TCSC1.Xref" in plant.candidate_signals()[0]


@pytest.mark.parametrize("reactance, limits", [(0.05, [0.0, 0.05]), (0.0, [0.0, 0.05])])
def test_a_tcsc_scheduled_on_a_limit_is_admissible_and_not_driven(reactance, limits):
    """On its limit, with its Xref no input, X stays at its schedule: the plant has the
    equilibrium and the linear model of the same TCSC with its limits strictly around the
    schedule (the component library's usual path); its Xref is no candidate input."""
    def plant(limits):
        return _plant(raw="kundur-two-area.raw", dyr="kundur-two-area.dyr",
                      facts={"TCSC1": {"branch": "7-8/1", "reactance": reactance,
                                       "limits": limits}},
                      inputs=["G1.Efd"], outputs=["TCSC1.X", "TCSC1.P", "line8-9.P"])

    on, inside = plant(limits), plant([reactance - 0.01, reactance + 0.01])
    eq_on, eq_inside = (p.equilibrium(OperatingPoint("base")) for p in (on, inside))
    assert eq_on.y[0] == pytest.approx(reactance, abs=1e-12)
    np.testing.assert_allclose(eq_on.x, eq_inside.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(eq_on.y, eq_inside.y, rtol=0, atol=1e-12)
    a, b = _linear(on), _linear(inside)
    for name in "ABCD":
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-12, atol=1e-12)
    assert "TCSC1.Xref" not in on.candidate_signals()[0]
    assert "TCSC1.Xref" in inside.candidate_signals()[0]
    with pytest.raises(ModelError, match=f"TCSC1.Xref cannot be driven: TCSC1's reactance "
                                         f"{reactance:g} is on its "
                                         f"{'upper' if reactance else 'lower'} limit"):
        on.with_signals(["TCSC1.Xref"], ["TCSC1.P"])


@pytest.mark.parametrize("gain", [50.0])
def test_an_svc_linearises_as_central_differences_say(tmp_path, gain):
    plant = _plant(**_with_svc(tmp_path, gain), inputs=["SVC1.Vref", "SVC1.Vs"],
                   outputs=["SVC1.B", "SVC1.Q", "bus8.V", "G1.omega"])
    eq = plant.equilibrium(OperatingPoint("base"))
    b, q, v8, _ = eq.y
    flow_q = eq.diagnostics["generators"]                   # the SVC is no generator
    assert "G5" not in flow_q and v8 == pytest.approx(1.0, abs=1e-10)
    assert q == pytest.approx(b * v8 ** 2) and -1.0 < b < 2.0
    assert "SVC1.Vref" in plant.candidate_signals()[0]
    analytic, numeric = _linear(plant), _linear(plant, "central-difference")
    for name in "ABCD":
        a, n = getattr(analytic, name), getattr(numeric, name)
        assert np.max(np.abs(a - n)) < 1e-6 * max(1.0, np.max(np.abs(n))), name
    # Vref and Vs enter the regulator's error with the same sign (PSS/E's VOTHSG)
    assert analytic.B[:, 0] == pytest.approx(analytic.B[:, 1], abs=1e-12)


def test_an_svc_without_gain_is_a_fixed_shunt(tmp_path):
    """With K -> 0 the SVC's susceptance no longer follows the voltage: the system is the
    network with a fixed shunt of its load-flow susceptance at bus 8 (a PQ bus), whose 23
    eigenvalues the plant's validated path gives, plus the regulator's own poles -1/T3 and
    -1/T5. The difference is of order K (here 1e-7)."""
    svc = _plant(**_with_svc(tmp_path, 1e-7), outputs=["SVC1.B"], inputs=["SVC1.Vref"])
    b = svc.equilibrium(OperatingPoint("base")).y[0]
    raw = RAW.replace("9, '1', 1, 0.0, 350.0", f"9, '1', 1, 0.0, 350.0\n8, '1', 1, 0.0, "
                                               f"{float(b) * 100.0!r}")
    (tmp_path / "shunt.raw").write_text(raw)
    shunt = _plant(raw=str(tmp_path / "shunt.raw"), dyr="kundur-two-area.dyr",
                   outputs=["bus8.V"], inputs=["G1.Efd"])
    v8 = shunt.equilibrium(OperatingPoint("base")).y[0]
    assert v8 == pytest.approx(1.0, abs=1e-9)        # the same operating point
    ours = np.linalg.eigvals(_linear(svc).A)
    expected = np.concatenate([np.linalg.eigvals(_linear(shunt).A), [-20.0, -50.0]])
    assert _match(ours, expected) < 1e-6


@pytest.mark.parametrize("facts, op, message", [
    ({"SVC1": {"branch": "7-8/1"}}, None, r"'SVC1': a FACTS device is named TCSC<k>"),
    ({"TCSC1": {"branch": "7-8"}}, None, r"facts: TCSC1: branch '7-8' names 2 circuits"),
    ({"TCSC1": {"branch": "7-9"}}, None, r"facts: TCSC1: branch: '7-9' is not a branch"),
    ({"TCSC1": {"branch": "7-8/1", "reactance": 0.06, "limits": [0, 0.05]}}, None,
     r"reactance 0.06 must lie within the limits \[0.0, 0.05\]"),
    ({"TCSC1": {"branch": "7-8/1", "reactance": 0.02, "limits": [0.05, 0.0]}}, None,
     r"limits \[0.05, 0.0\] must be \[X_min, X_max\] with X_min < X_max"),
    ({"TCSC1": {"branch": "7-8/1", "limits": [0.0, 0.05]}}, None,
     r"inputs: TCSC1.Xref cannot be driven: TCSC1's reactance 0 is on its lower limit"),
    ({"TCSC1": {"branch": "7-8/1", "reactance": 0.11}}, None,
     r"facts: TCSC1: reactance 0.11 is not below the branch's series reactance 0.11 pu"),
    ({"TCSC1": {"branch": "7-8/1"}}, {"lines_out": ["7-8/1"]},
     r"lines_out: '7-8/1' carries TCSC1"),
])
def test_bad_tcsc_data_are_one_line_errors(facts, op, message):
    with pytest.raises((ModelError, ValueError), match=message) as info:
        plant = _plant(raw="kundur-two-area.raw", dyr="kundur-two-area.dyr", facts=facts,
                       inputs=["TCSC1.Xref"] if "Xref" in message else ["G1.Pm"])
        plant.equilibrium(OperatingPoint("x", op or {}))
    assert "\n" not in str(info.value).strip() or "validation error" in str(info.value)


def test_bad_svc_records_are_one_line_errors(tmp_path):
    files = _with_svc(tmp_path, 50.0)
    raw = Path(files["raw"]).read_text()
    Path(files["raw"]).write_text(raw.replace("8, '1', 0.0, 0.0,", "8, '1', 10.0, 0.0,"))
    with pytest.raises(ModelError, match=r"svc.raw:\d+: generator 8 '1' holds the SVC of "
                                         r".*svc.dyr:\d+ \(CSVGN1\) and must schedule PG = 0"):
        _plant(**files)
    Path(files["raw"]).write_text(raw)
    Path(files["dyr"]).write_text(DYR + SVC_DYR.format(k=50.0) + DYR.splitlines()[-1]
                                  .replace("4 'GENROU'", "8 'GENROU'") + "\n")
    with pytest.raises(ModelError, match=r"svc.dyr:\d+: G5 holds a CSVGN1 SVC"):
        _plant(**files)


def test_siting_ranks_the_facts_devices_with_their_own_signals(tmp_path):
    """The SVC at bus 8 and the TCSC on the 7-8 corridor are candidate sites (Vref with the
    SVC's voltage, Xref with the TCSC's power, "local" pairing) beside the machines; the
    TCSC's residue for the inter-area mode equals lim (s - lambda) G(s) of its own transfer
    function (a second method: no eigenvector)."""
    from tcscframe.analysis.siting import rank_sites

    files = _with_svc(tmp_path, 50.0)
    raw = Path(_single_tie(tmp_path)).read_text()
    raw = raw.replace("8, 'B8', 230.0, 1,", "8, 'B8', 230.0, 2,").replace(
        "0 / END OF GENERATOR DATA", SVC_GEN + "0 / END OF GENERATOR DATA")
    Path(files["raw"]).write_text(raw)
    plant = _plant(**files, facts={"TCSC1": {"branch": "7-8", "reactance": 0.044,
                                             "time_constant": 0.01}})
    inputs, outputs = plant.candidate_signals()
    assert inputs[-2:] == ("SVC1.Vref", "TCSC1.Xref")
    assert outputs[-2:] == ("SVC1.V", "TCSC1.P")
    model = _linear(plant.with_signals(inputs, outputs))
    result = rank_sites([model], max_damping=0.2)
    inter_area = min(result.modes, key=lambda m: abs(m.eigenvalues[0].imag))
    ranking = result.ranking(inter_area.label)
    assert {m.input for m in ranking} >= {"SVC1.Vref", "TCSC1.Xref", "G1.Efd"}
    measure = next(m for m in ranking if m.input == "TCSC1.Xref")
    own = _linear(plant.with_signals(["TCSC1.Xref"], ["TCSC1.P"]))
    lam = inter_area.eigenvalues[0]
    limit = []
    for eps in (1e-6, 5e-7):
        s = lam + eps * abs(lam)
        limit.append(eps * abs(lam) * own.C[0] @ np.linalg.solve(s * np.eye(len(own.A))
                                                                 - own.A, own.B[:, 0]))
    assert measure.residue == pytest.approx(abs(2 * limit[1] - limit[0]), rel=1e-5)
