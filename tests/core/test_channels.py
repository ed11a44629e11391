"""A decentralised controller is split into its devices and each is exported as lead-lag
blocks; a coupled one is not split."""

import numpy as np
import scipy.linalg as sla

from tcscframe.lti.channels import siso_channels
from tcscframe.run.deploy import leadlag_export, pss_con_text
from tcscframe.types import LinearModel


def _pss(gain, washout, lead, lag, prefix):
    """gain * sT_w/(1+sT_w) * (1+sT1)/(1+sT2) as a two-state model."""
    # washout state w' = (u - w)/T_w, v = u - w; lead-lag state z' = (v - z)/T2,
    # y = gain (T1/T2 v + (1 - T1/T2) z)
    A = np.array([[-1 / washout, 0.0], [-1 / lag, -1 / lag]])
    B = np.array([[1 / washout], [1 / lag]])
    C = gain * np.array([[-lead / lag, 1 - lead / lag]])
    D = gain * np.array([[lead / lag]])
    return LinearModel(A, B, C, D, (f"{prefix}.w", f"{prefix}.z"), (f"{prefix}.omega",),
                       (f"{prefix}.Vref",))


def _stack(parts, order):
    A = sla.block_diag(*[p.A for p in parts])
    B = sla.block_diag(*[p.B for p in parts])
    C = sla.block_diag(*[p.C for p in parts])
    D = sla.block_diag(*[p.D for p in parts])
    P = np.eye(A.shape[0])[order]   # a permutation of the states hides the blocks
    return LinearModel(P @ A @ P.T, P @ B, C @ P.T, D,
                       tuple(np.array(sum((p.state_names for p in parts), ()))[order]),
                       sum((p.input_names for p in parts), ()),
                       sum((p.output_names for p in parts), ()), name="K")


def _response(model, f):
    s = 2j * np.pi * f
    return (model.C @ np.linalg.solve(s * np.eye(model.A.shape[0]) - model.A, model.B)
            + model.D)[0, 0]


def test_a_block_diagonal_controller_splits_into_its_devices_and_exports_each():
    parts = [_pss(20.0, 10.0, 0.4, 0.05, "G9"), _pss(12.0, 5.0, 0.3, 0.03, "G5")]
    controller = _stack(parts, [2, 0, 3, 1])
    channels = siso_channels(controller)
    assert [c.input_names for c in channels] == [("G9.omega",), ("G5.omega",)]
    for channel, part in zip(channels, parts):
        for f in (0.1, 0.5, 1.3, 3.0):
            assert abs(_response(channel, f) - _response(part, f)) < 1e-12 * abs(
                _response(part, f))
    export = leadlag_export(controller)
    assert export["chain"] is None            # the 2 x 2 controller is no SISO block
    devices = export["devices"]
    assert [d["input"] for d in devices] == [["G9.omega"], ["G5.omega"]]
    for device, part in zip(devices, parts):
        chain = device["chain"]
        assert chain["exact"] and len(chain["washouts_s"]) == 1
        assert abs(chain["washouts_s"][0] - {"G9.omega": 10.0, "G5.omega": 5.0}[
            device["input"][0]]) < 1e-9
    text = pss_con_text(export, "full")
    assert "decentralised, 2 devices" in text
    rows = [line.split() for line in text.splitlines() if line and not line.startswith("%")]
    assert [row[1] for row in rows] == ["9", "5"]   # PST's machine column: G9, then G5


def test_a_coupled_controller_is_not_split():
    parts = [_pss(20.0, 10.0, 0.4, 0.05, "G9"), _pss(12.0, 5.0, 0.3, 0.03, "G5")]
    controller = _stack(parts, [0, 1, 2, 3])
    A = controller.A.copy()
    A[0, 3] = 1e-9                            # the slightest coupling joins the devices
    coupled = LinearModel(A, controller.B, controller.C, controller.D,
                          controller.state_names, controller.input_names,
                          controller.output_names)
    assert siso_channels(coupled) is None
    assert "devices" not in leadlag_export(coupled)
    one = parts[0]
    assert siso_channels(one) is None
