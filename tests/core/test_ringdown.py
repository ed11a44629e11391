"""The ring-down comparison of the ``simulate`` stage (``simulation.ring_downs``,
:mod:`tcscframe.run.ringdown`): on analytic responses, and the section's checks."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.errors import ConfigurationError
from tcscframe.run.ringdown import compare_ring_down
from tcscframe.schema import RingDownSpec, load_experiment
from tcscframe.types import SimulationResult

SLOW = complex(-0.05, 2 * np.pi * 0.4)     # 0.4 Hz, 1.99 %
FAST = complex(-0.6, 2 * np.pi * 1.3)      # 1.3 Hz, 7.33 %


def _response(poles, t_event=1.0, duration=20.0):
    """A plant at rest until ``t_event``, then a sum of exactly damped cosines (one per pole)
    and a constant offset: a ring-down whose modes are known exactly."""
    t = np.arange(0.0, duration + 1e-9, 0.01)
    tau = np.clip(t - t_event, 0.0, None)
    y = 0.3 + sum(np.exp(p.real * tau) * np.cos(p.imag * tau + k) * (t >= t_event)
                  for k, p in enumerate(poles))
    y = np.asarray(y, float)[:, None]
    return SimulationResult(t=t, x=y, y=y, u=np.zeros((t.size, 0)), xc=np.zeros((t.size, 0)),
                            state_names=("x",), output_names=("y",), input_names=())


def _ring(**changes):
    return RingDownSpec(**{"label": "pulse", "signal": "y", "window_s": (1.5, 20.0),
                           "band_hz": (0.3, 0.5), "operating_point": "base", **changes})


def _damping(s):
    return -s.real / abs(s)


def test_the_identified_mode_is_paired_with_the_nearest_linear_eigenvalue_in_the_band():
    sim = _response([SLOW, FAST])
    # the linear model: the slow mode off by one point of damping, a neighbour in the band,
    # the fast mode outside it
    shifted = complex(-(0.0199 + 0.01) * abs(SLOW), SLOW.imag)
    linear = np.array([shifted, shifted.conjugate(), complex(-0.9, 2 * np.pi * 0.47),
                       FAST, FAST.conjugate(), -3.0])
    out = compare_ring_down(sim, _ring(), linear)
    assert out["identified"]["frequency_hz"] == pytest.approx(0.4, abs=1e-8)
    assert out["identified"]["damping_ratio"] == pytest.approx(_damping(SLOW), abs=1e-8)
    assert out["linear"]["eigenvalue"] == pytest.approx([shifted.real, shifted.imag])
    assert out["damping_difference"] == pytest.approx(_damping(SLOW) - _damping(shifted),
                                                      abs=1e-8)
    assert not out["agrees"]                   # 1 point apart, half a point allowed
    assert compare_ring_down(sim, _ring(damping_tolerance=0.011), linear)["agrees"]
    exact = compare_ring_down(sim, _ring(), np.array([SLOW, FAST]))
    assert exact["agrees"] and abs(exact["damping_difference"]) < 1e-8


def test_a_band_without_a_linear_mode_or_an_identified_one_is_said_and_does_not_agree():
    sim = _response([SLOW, FAST])
    none_linear = compare_ring_down(sim, _ring(), np.array([FAST, FAST.conjugate()]))
    assert not none_linear["agrees"] and "no mode in the band" in none_linear["error"]
    assert none_linear["identified"]["frequency_hz"] == pytest.approx(0.4, abs=1e-8)
    silent = compare_ring_down(sim, _ring(band_hz=(2.0, 3.0)), np.array([SLOW, FAST]))
    assert not silent["agrees"] and "no oscillatory mode" in silent["error"]
    unrecorded = compare_ring_down(sim, _ring(signal="G1.omega"), np.array([SLOW]))
    assert not unrecorded["agrees"] and "no signal 'G1.omega'" in unrecorded["error"]


def test_windows_and_bands_must_be_ordered():
    with pytest.raises(ValueError, match="window_s"):
        _ring(window_s=(5.0, 2.0))
    with pytest.raises(ValueError, match="band_hz"):
        _ring(band_hz=(0.5, 0.3))


EXPERIMENT = """\
name: ring-down-check
plant:
  name: pst-case
  parameters: {file: datane, inputs: [G1.Vref], outputs: [G1.omega]}
operating_points:
  - name: base
lineariser: {name: analytic}
uncertainty: {name: polytope}
simulation:
  name: scipy-dae
  duration: 10.0
  events:
    - {time: 0.5, changes: {loads: {'20': {p: 1.1}}}}
    - {time: 0.6, changes: {}}
  ring_downs:
    - {signal: %s, window_s: [1.0, %s], band_hz: [0.45, 0.75], operating_point: %s}
"""


@pytest.mark.parametrize("signal, end, point, field, message", [
    ("G1.omega", 10.0, "bsae", "simulation.ring_downs.0.operating_point",
     "unknown operating point; defined: base"),
    ("G1.omgea", 10.0, "base", "simulation.ring_downs.0.signal", "unknown signal 'G1.omgea'"),
    ("G1.omega", 12.0, "base", "simulation.ring_downs.0.window_s",
     "after the simulation's duration (10.0 s)"),
])
def test_a_wrong_ring_down_is_named_at_its_line(write_yaml, signal, end, point, field, message):
    path = write_yaml(EXPERIMENT % (signal, end, point))
    with pytest.raises(ConfigurationError) as info:
        load_experiment(path)
    [(file, line, found, text)] = info.value.issues
    assert (file, found) == (str(path), field) and message in text, text
    assert line == 16


def test_a_ring_down_of_a_state_passes_validate(write_yaml):
    load_experiment(write_yaml(EXPERIMENT % ("G5.omega", 10.0, "base")))
