"""The ring-down comparison of the ``simulate`` stage (``simulation.ring_downs``,
:mod:`tcscframe.run.ringdown`): on analytic responses, and the section's checks."""

from __future__ import annotations

import numpy as np
import pytest

from scipy.signal import lsim

from tcscframe.errors import ConfigurationError
from tcscframe.lti.loops import closed_loop
from tcscframe.run.ringdown import compare_ring_down
from tcscframe.schema import RingDownSpec, load_experiment
from tcscframe.types import LinearModel, SimulationResult

SLOW = complex(-0.05, 2 * np.pi * 0.4)     # 0.4 Hz, 1.99 %
CLOSE = complex(-0.3, 2 * np.pi * 0.43)    # 0.43 Hz, 11.0 %: beside SLOW in the band
FAST = complex(-0.6, 2 * np.pi * 1.3)      # 1.3 Hz, 7.33 %


def _modal(poles, observe=None, name="plant"):
    """A real modal model: one 2x2 block ``[[s, w], [-w, s]]`` per pole, the output the sum
    of the blocks' first states (weights ``observe``); its free response from ``x0`` is an
    exact sum of damped cosines."""
    n = 2 * len(poles)
    A = np.zeros((n, n))
    for k, p in enumerate(poles):
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[p.real, p.imag], [-p.imag, p.real]]
    weights = np.ones(len(poles)) if observe is None else np.asarray(observe, float)
    C = np.zeros((1, n))
    C[0, 0::2] = weights
    return LinearModel(A, np.ones((n, 1)), C, np.zeros((1, 1)), name=name,
                       state_names=[f"x{k}" for k in range(n)], input_names=["u"],
                       output_names=["y"])


def _free_response(loop, x0, t_event=1.0, duration=20.0, n_plant=None):
    """The loop at rest until ``t_event``, then its free response from ``x0`` (scipy's lsim
    of the loop), split into plant and controller states as a simulator records them."""
    t = np.arange(0.0, duration + 1e-9, 0.01)
    after = t >= t_event
    _, y, x = lsim((loop.A, loop.B, loop.C, loop.D), np.zeros(after.sum()), t[after] - t_event,
                   X0=x0)
    states = np.zeros((t.size, loop.n_states))
    states[after] = x
    outputs = np.zeros((t.size, loop.n_outputs))
    outputs[after] = np.reshape(y, (after.sum(), -1))
    n_plant = loop.n_states if n_plant is None else n_plant
    return SimulationResult(t=t, x=states[:, :n_plant], y=outputs, u=np.zeros((t.size, 1)),
                            xc=states[:, n_plant:], state_names=loop.state_names[:n_plant],
                            output_names=loop.output_names, input_names=("u",))


def _ring(**changes):
    return RingDownSpec(**{"label": "pulse", "signal": "y", "window_s": (1.5, 20.0),
                           "band_hz": (0.3, 0.5), "operating_point": "base", **changes})


def _damping(s):
    return -s.real / abs(s)


def test_every_observed_mode_of_a_closed_loop_free_response_is_recovered():
    """The closed loop of a plant with two close modes in the band (0.40 Hz at 2 %, 0.43 Hz at
    11 %) and a fast one outside it, with a one-state controller; its own lsim response:
    both in-band eigenvalues (numpy) are observed and identified to 1e-7 (with the default order; the pencil's own default 1e-3 drops the controller's pole and misses by 3e-4), each paired with
    itself, not with its neighbour."""
    plant = _modal([SLOW, CLOSE, FAST])
    controller = LinearModel(np.array([[-2.0]]), np.array([[1.0]]), np.array([[0.05]]),
                             np.array([[0.02]]), name="k", state_names=["c"],
                             input_names=["y"], output_names=["u"])
    loop = closed_loop(plant, controller)
    x0 = np.r_[1.0, 0.0, 0.8, 0.3, 0.5, 0.0, 0.0]
    sim = _free_response(loop, x0, n_plant=plant.n_states)
    out = compare_ring_down(sim, _ring(), loop, np.zeros(loop.n_states))
    eigenvalues = np.linalg.eigvals(loop.A)
    in_band = eigenvalues[(eigenvalues.imag >= 2 * np.pi * 0.3)
                          & (eigenvalues.imag <= 2 * np.pi * 0.5)]
    in_band = in_band[np.argsort(in_band.imag)]
    assert len(out["modes"]) == 2 and out["agrees"] and "error" not in out
    for mode, expected in zip(out["modes"], in_band):
        assert mode["observed"]
        assert complex(*mode["linear"]["eigenvalue"]) == pytest.approx(expected, abs=1e-9)
        assert complex(*mode["identified"]["eigenvalue"]) == pytest.approx(expected, abs=1e-7)
        assert abs(mode["damping_difference"]) < 1e-8
    # the predicted amplitudes (at the window's start) are those the fit finds
    for mode in out["modes"]:
        assert mode["identified"]["amplitude"] == pytest.approx(mode["predicted_amplitude"],
                                                                rel=1e-6)


def test_a_mode_off_by_a_point_fails_and_a_distant_one_is_not_paired():
    sim = _free_response(_modal([SLOW, FAST]), np.r_[1.0, 0.0, 1.0, 0.0])
    shifted = complex(-(_damping(SLOW) + 0.01) * abs(SLOW), SLOW.imag)
    prediction = _modal([shifted, FAST])
    out = compare_ring_down(sim, _ring(), prediction, np.zeros(4))
    [mode] = out["modes"]
    assert mode["identified"]["damping_ratio"] == pytest.approx(_damping(SLOW), abs=1e-7)
    assert mode["damping_difference"] == pytest.approx(_damping(SLOW) - _damping(shifted),
                                                       abs=1e-8)
    assert not mode["agrees"] and not out["agrees"]
    assert compare_ring_down(sim, _ring(damping_tolerance=0.011), prediction,
                             np.zeros(4))["agrees"]
    # a prediction at 0.47 Hz, 15 % lies 20 % of |s| from the response's 0.40 Hz mode
    distant = complex(-0.15 * 2 * np.pi * 0.47 / np.sqrt(1 - 0.15 ** 2), 2 * np.pi * 0.47)
    far = compare_ring_down(sim, _ring(), _modal([distant, FAST]), np.zeros(4))
    assert "identified" not in far["modes"][0] and not far["agrees"]
    assert "no identified mode within 0.1 |s|" in far["error"]
    assert compare_ring_down(sim, _ring(pairing_distance=0.3), _modal([distant, FAST]),
                             np.zeros(4))["modes"][0]["identified"]


def test_a_mode_the_signal_does_not_observe_is_reported_not_compared():
    """The output does not see the 0.43 Hz block (weight 0): its predicted amplitude is zero,
    it is not compared, and the 0.40 Hz mode alone decides."""
    model = _modal([SLOW, CLOSE, FAST], observe=[1.0, 0.0, 1.0])
    sim = _free_response(model, np.r_[1.0, 0.0, 1.0, 0.0, 1.0, 0.0])
    out = compare_ring_down(sim, _ring(), model, np.zeros(6))
    slow, close = out["modes"]
    assert slow["observed"] and slow["agrees"] and abs(slow["damping_difference"]) < 1e-7
    assert not close["observed"] and close["predicted_amplitude"] < 1e-12
    assert "identified" not in close and out["agrees"]
    # RMS over the 18.5 s window: 0.212 of the initial amplitude at 11 % damping, 0.477 at
    # 2 %; a weight of 0.2 gives 0.089 of the slow mode's RMS (below 10 %: not compared),
    # 0.5 gives 0.22 (compared, and here not identified: the response has no such mode)
    weak = _modal([SLOW, CLOSE, FAST], observe=[1.0, 0.2, 1.0])
    assert not compare_ring_down(sim, _ring(), weak, np.zeros(6))["modes"][1]["observed"]
    strong = compare_ring_down(sim, _ring(), _modal([SLOW, CLOSE, FAST],
                                                    observe=[1.0, 0.5, 1.0]), np.zeros(6))
    assert strong["modes"][1]["observed"] and not strong["agrees"]


def test_a_band_without_a_linear_mode_or_an_identified_one_is_said_and_does_not_agree():
    model = _modal([SLOW, FAST])
    sim = _free_response(model, np.r_[1.0, 0.0, 1.0, 0.0])
    outside = complex(-1.0, 2 * np.pi * 2.0)
    none_linear = compare_ring_down(sim, _ring(), _modal([FAST, outside]), np.zeros(4))
    assert not none_linear["agrees"] and "no mode in the band" in none_linear["error"]
    silent = compare_ring_down(_free_response(_modal([FAST]), np.r_[1.0, 0.0]), _ring(),
                               _modal([SLOW]), np.zeros(2))
    assert not silent["agrees"] and "no identified mode" in silent["error"]
    unrecorded = compare_ring_down(sim, _ring(signal="G1.omega"), model, np.zeros(4))
    assert not unrecorded["agrees"] and "no signal 'G1.omega'" in unrecorded["error"]
    other = compare_ring_down(sim, _ring(), _modal([SLOW]), np.zeros(2))
    assert not other["agrees"] and "4 simulated states, 2 in the linear model" in other["error"]


def _drifting(poles, weights, name="plant"):
    """A modal model (blocks as in :func:`_modal`) plus a drift common to every output: states
    ``d1' = d2``, ``d2' = -0.1 d2`` (a zero and a slow real pole: from ``d2 = v`` the outputs
    drift by ``10 v (1 - exp(-0.1 t))``). Output ``j`` is ``weights[j] @ blocks + d1``."""
    n = 2 * len(poles) + 2
    A = np.zeros((n, n))
    for k, p in enumerate(poles):
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[p.real, p.imag], [-p.imag, p.real]]
    A[-2, -1], A[-1, -1] = 1.0, -0.1
    C = np.zeros((len(weights), n))
    C[:, 0:-2:2] = np.asarray(weights, float)
    C[:, -2] = 1.0
    return LinearModel(A, np.ones((n, 1)), C, np.zeros((len(weights), 1)), name=name,
                       state_names=[f"x{k}" for k in range(n)], input_names=["u"],
                       output_names=[f"y{j}" for j in range(len(weights))])


def _joint_ring(**changes):
    return _ring(signal="y0", with_signals=["y1"], reference=["y0", "y1", "y2"], **changes)


def test_signals_fitted_jointly_relative_to_their_mean_drop_the_drift():
    """Two close modes (0.40 Hz at 2 %, 0.43 Hz at 11 %) that two outputs see in opposite
    proportions, a fast mode in a third, and a drift common to all three that is larger than
    the swing: fitted jointly relative to the outputs' mean, both in-band eigenvalues are
    identified to 1e-7, and the predicted amplitudes (root-sum-square over the two relative
    signals, from the rows of the relative signals) are the fitted ones."""
    model = _drifting([SLOW, CLOSE, FAST], [[1.0, 0.2, 0.0], [0.2, 1.0, 0.0], [0.0, 0.0, 0.5]])
    x0 = np.r_[1.0, 0.0, 0.0, 0.8, 0.5, 0.0, 0.0, 0.5]
    sim = _free_response(model, x0)
    out = compare_ring_down(sim, _joint_ring(), model, np.zeros(model.n_states))
    assert out["with_signals"] == ["y1"] and out["reference"] == ["y0", "y1", "y2"]
    assert out["agrees"] and "error" not in out and len(out["modes"]) == 2
    for mode, expected in zip(out["modes"], (SLOW, CLOSE)):
        assert mode["observed"]
        assert complex(*mode["identified"]["eigenvalue"]) == pytest.approx(expected, abs=1e-7)
        assert mode["identified"]["amplitude"] == pytest.approx(mode["predicted_amplitude"],
                                                                rel=1e-5)
    # the rows subtract the outputs' mean: the 0.40 Hz block is seen with weights
    # 1 - 0.4 and 0.2 - 0.4 (its state's amplitude exp(-0.05 * 0.5) at the window's start)
    expected = np.hypot(0.6, 0.2) * np.exp(SLOW.real * 0.5)
    assert out["modes"][0]["predicted_amplitude"] == pytest.approx(expected, rel=1e-9)


def test_a_mode_absent_from_the_response_is_not_identified_rather_than_mis_paired():
    """The prediction has the 0.43 Hz, 11 % mode (and a 0.42 Hz mode at 25 %) beside the
    0.40 Hz one, the response (the same model without them) has the 0.40 Hz mode only: the
    0.40 Hz mode is identified and agrees; the other two are observed by the prediction and
    reported as not identified, never paired with the 0.40 Hz mode that lies 12 % and 25 %
    of their |s| away; the window does not agree and says why."""
    heavy = complex(-0.25 * 2 * np.pi * 0.42 / np.sqrt(1 - 0.25 ** 2), 2 * np.pi * 0.42)
    weights = [[1.0, 0.5, 0.8, 0.0], [0.2, 1.0, 1.0, 0.0], [0.0, 0.0, 0.0, 0.5]]
    prediction = _drifting([SLOW, CLOSE, heavy, FAST], weights)
    response = _drifting([SLOW, CLOSE, heavy, FAST], [[1.0, 0, 0, 0], [0.2, 0, 0, 0],
                                                      [0.0, 0, 0, 0.5]])
    x0 = np.r_[1.0, 0.0, 0.0, 0.8, 1.0, 0.0, 0.5, 0.0, 0.0, 0.5]
    out = compare_ring_down(_free_response(response, x0), _joint_ring(), prediction,
                            np.zeros(prediction.n_states))
    slow, second, third = out["modes"]
    assert slow["agrees"] and abs(slow["damping_difference"]) < 1e-7
    for mode in (second, third):
        assert mode["observed"] and "identified" not in mode and not mode["agrees"]
    assert not out["agrees"] and "no identified mode within 0.1 |s|" in out["error"]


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
     "unknown operating point; defined: base (or 'trajectory')"),
    ("G1.omgea", 10.0, "base", "simulation.ring_downs.0.signal", "unknown signal 'G1.omgea'"),
    ("G1.omega", 12.0, "base", "simulation.ring_downs.0.window_s",
     "after the simulation's duration (10.0 s)"),
    ("G1.omega, with_signals: [G2.omega]", 10.0, "base, reference: [G2.omega, G3.omgea]",
     "simulation.ring_downs.0.reference.1", "unknown signal 'G3.omgea'"),
    ("G1.omega, with_signals: [G2.omgea]", 10.0, "base",
     "simulation.ring_downs.0.with_signals.0", "unknown signal 'G2.omgea'"),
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


def test_the_trajectory_model_after_an_event_is_the_new_equilibrium_s():
    """A machine on an infinite bus settles at a new equilibrium after a 5 % step of its
    mechanical power: linearised on the simulated trajectory long after the step, the plant
    after the event (it has no analytic Jacobians: central differences) is the linearisation
    at the equilibrium of the plant with that power, computed separately; the plant before
    the event is 1.4 % away in its swing mode."""
    from types import SimpleNamespace

    from tcscframe.run.trajectory import trajectory_model
    from tcscframe.types import Event, OperatingPoint
    from tcscframe_linearisers.plugin import CentralDifferenceLineariser
    from tcscframe_simulation.example_plants import SmibPlant
    from tcscframe_simulation.simulator import ScipyDaeSimulator

    plant = SmibPlant({"damping": 20.0})
    start = plant.equilibrium(OperatingPoint("base", {}))
    events = [Event(1.0, {"mechanical_power": 1.05})]
    sim = ScipyDaeSimulator({"rtol": 1e-9, "atol": 1e-11}).simulate(plant, start, None,
                                                                    events, 20.0)
    context = SimpleNamespace(
        experiment=SimpleNamespace(operating_points=[SimpleNamespace(name="base",
                                                                     parameters={})]),
        plant=lambda parameters=None: plant)
    spec = SimpleNamespace(events=events, operating_point=None, plant_parameters={})
    ring = _ring(signal="speed_deviation", window_s=(15.0, 20.0), band_hz=(0.5, 2.0),
                 operating_point="trajectory")
    model, x_mean, xc_mean = trajectory_model(context, spec, ring, sim)
    stepped = SmibPlant({"damping": 20.0, "mechanical_power": 0.84})
    expected = CentralDifferenceLineariser().linearise(
        stepped, stepped.equilibrium(OperatingPoint("base", {})))
    assert np.allclose(model.A, expected.A, rtol=1e-5, atol=1e-6)
    assert np.allclose(model.B, expected.B, rtol=1e-5, atol=1e-6)
    assert xc_mean.size == 0 and x_mean[0] == pytest.approx(
        stepped.equilibrium(OperatingPoint("base", {})).x[0], abs=1e-6)
    before = CentralDifferenceLineariser().linearise(plant, start)
    swing = [max(np.linalg.eigvals(a), key=lambda s: s.imag) for a in (model.A, before.A)]
    assert abs(swing[0] - swing[1]) > 0.01 * abs(swing[1])  # 1.4 %: the test can fail


def test_the_trajectory_model_calls_the_plant_s_equations_by_position():
    """The Plant interface defines ``f(x, z, u)``, ``g`` and ``h`` by position: a plant whose
    equations take positional-only parameters of its own names is linearised on the trajectory
    exactly as the same plant with the interface's names."""
    from types import SimpleNamespace

    from tcscframe.run.trajectory import trajectory_model
    from tcscframe.types import Event, OperatingPoint
    from tcscframe_simulation.example_plants import SmibPlant
    from tcscframe_simulation.simulator import ScipyDaeSimulator

    class OwnNames(SmibPlant):
        def f(self, states, algebraic, inputs, /):
            return super().f(states, algebraic, inputs)

        def g(self, states, algebraic, inputs, /):
            return super().g(states, algebraic, inputs)

        def h(self, states, algebraic, inputs, /):
            return super().h(states, algebraic, inputs)

        def perturbed(self, changes):
            return OwnNames(super().perturbed(changes).parameters)

    events = [Event(1.0, {"mechanical_power": 1.05})]
    ring = _ring(signal="speed_deviation", window_s=(5.0, 10.0), band_hz=(0.5, 2.0),
                 operating_point="trajectory")
    spec = SimpleNamespace(events=events, operating_point=None, plant_parameters={})
    models = []
    for plant in (SmibPlant({"damping": 20.0}), OwnNames({"damping": 20.0})):
        start = plant.equilibrium(OperatingPoint("base", {}))
        sim = ScipyDaeSimulator({"rtol": 1e-9, "atol": 1e-11}).simulate(plant, start, None,
                                                                        events, 10.0)
        context = SimpleNamespace(
            experiment=SimpleNamespace(operating_points=[SimpleNamespace(name="base",
                                                                         parameters={})]),
            plant=lambda parameters=None, plant=plant: plant)
        models.append(trajectory_model(context, spec, ring, sim)[0])
    np.testing.assert_allclose(models[1].A, models[0].A, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(models[1].B, models[0].B, rtol=1e-6, atol=1e-9)


def test_a_trajectory_window_needs_a_span_when_its_band_starts_at_0_hz(write_yaml):
    """The default span is one period of the band's lower edge, which 0 Hz does not have:
    refused with what to set, at the ring-down's line; an explicit span, or a named operating
    point, is accepted."""
    from pydantic import ValidationError

    path = write_yaml((EXPERIMENT % ("G1.omega", 10.0, "trajectory")).replace(
        "band_hz: [0.45, 0.75]", "band_hz: [0.0, 0.75]"))
    with pytest.raises(ConfigurationError) as info:
        load_experiment(path)
    [(file, line, _found, text)] = info.value.issues
    assert (file, line) == (str(path), 16) and "starts at 0 Hz" in text, text

    with pytest.raises(ValidationError, match=r"band_hz \[0\.0, 2\.0\] starts at 0 Hz, which "
                                              r"has no period .*set trajectory_average_s"):
        _ring(band_hz=(0.0, 2.0), operating_point="trajectory")
    assert _ring(band_hz=(0.0, 2.0), operating_point="trajectory",
                 trajectory_average_s=2.5).trajectory_average_s == 2.5
    assert _ring(band_hz=(0.0, 2.0)).operating_point == "base"
    from tcscframe.run.trajectory import averaging_span

    assert averaging_span(_ring(band_hz=(0.4, 2.0), operating_point="trajectory")) == 2.5
    # a specification built without the schema's check is refused by the stage itself
    unchecked = RingDownSpec.model_construct(**{**dict(_ring()), "band_hz": (0.0, 2.0),
                                                "operating_point": "trajectory"})
    from tcscframe.errors import ModelError

    with pytest.raises(ModelError, match="starts at 0 Hz, no period to average"):
        averaging_span(unchecked)


def test_a_trajectory_window_the_run_did_not_reach_is_that_window_s_error():
    """A run that ended before a window (``on_failure: truncate``, here a shorter simulation)
    has no trajectory to linearise on: that window is reported as not agreeing with the
    reason, as a window at a named operating point is ("0 samples in the window"), and the
    other runs' comparisons are kept, instead of the whole stage failing."""
    from types import SimpleNamespace

    from tcscframe.run.ringdown import ring_down_comparisons
    from tcscframe.types import Event, OperatingPoint
    from tcscframe_simulation.example_plants import SmibPlant
    from tcscframe_simulation.simulator import ScipyDaeSimulator

    plant = SmibPlant({"damping": 20.0})
    start = plant.equilibrium(OperatingPoint("base", {}))
    events = [Event(1.0, {"mechanical_power": 1.05})]
    simulate = ScipyDaeSimulator({"rtol": 1e-8, "atol": 1e-10}).simulate
    full, cut = (simulate(plant, start, None, events, end) for end in (6.0, 1.2))
    ring = _ring(signal="speed_deviation", window_s=(1.5, 6.0), band_hz=(0.5, 2.0),
                 operating_point="trajectory", trajectory_average_s=0.0)
    spec = SimpleNamespace(events=events, operating_point=None, plant_parameters={},
                           ring_downs=[ring])
    context = SimpleNamespace(
        experiment=SimpleNamespace(operating_points=[SimpleNamespace(name="base",
                                                                     parameters={})],
                                   simulation=spec, lineariser=SimpleNamespace(
                                       name="central-difference", parameters={})),
        plant=lambda parameters=None: plant,
        registry=SimpleNamespace(create=lambda *args: None))
    out = ring_down_comparisons(context, {"full": full, "cut": cut},
                                {"full": None, "cut": None})
    assert "error" not in out["full"][0] and out["full"][0]["modes"]
    (window,) = out["cut"]
    assert not window["agrees"] and "no simulated sample" in window["error"]
    assert window["label"] == "pulse" and window["window_s"] == [1.5, 6.0]


def test_a_window_s_error_is_its_message_without_the_key_error_s_quotes():
    """The record's and report's ``error`` is the message itself: neither the quotes a
    ``KeyError`` puts around it nor a stripped quote of the message."""
    model = _modal([SLOW, FAST])
    sim = _free_response(model, np.r_[1.0, 0.0, 1.0, 0.0])
    states = compare_ring_down(sim, _ring(), _modal([SLOW]), np.zeros(2))["error"]
    assert states == "4 simulated states, 2 in the linear model"
    signal = compare_ring_down(sim, _ring(signal="G1.omega"), model, np.zeros(4))["error"]
    assert signal == "no signal 'G1.omega'; outputs are ['y']"
