"""The ``scipy-dae`` simulator against answers known independently of it.

- a linear DAE (exact solution: a matrix exponential), open loop and with a controller whose
  feedthrough closes an algebraic loop, compared with :func:`tcscframe.lti.loops.closed_loop`;
- a single-machine infinite-bus DAE whose swing mode is analytic without load, and otherwise
  the eigenvalue of a central-difference linearisation written here;
- flat start, events, limits, failures and bad input.
"""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.errors import ConfigurationError, ModelError
from tcscframe.analysis.identification import (dominant_mode, oscillation_envelope_decay,
                                               settling_time)
from tcscframe.interfaces import Plant
from tcscframe.lti.loops import closed_loop
from tcscframe.types import Equilibrium, Event, LinearModel, OperatingPoint, damping_ratio
from tcscframe_simulation.dae import AlgebraicSolveError, ClosedLoopDae
from tcscframe_simulation.example_plants import SmibPlant
from tcscframe_simulation.simulator import ScipyDaeSimulator

from tcscframe.testing.plants import affine_step, eliminated, linear_dae

TIGHT = {"rtol": 1e-9, "atol": 1e-11, "algebraic_tolerance": 1e-12}


# --------------------------------------------------------------------------------------------
# Helpers written independently of the simulator
# --------------------------------------------------------------------------------------------
def central_difference_model(plant, equilibrium, step=1e-6) -> LinearModel:
    """The plant linearised by central differences with z eliminated."""
    x, z, u = (np.asarray(v, float) for v in (equilibrium.x, equilibrium.z, equilibrium.u))

    def jac(fn, which):
        args = [x, z, u]
        base = args[which]
        columns = []
        for i in range(base.size):
            plus, minus = base.copy(), base.copy()
            plus[i] += step
            minus[i] -= step
            a, b = list(args), list(args)
            a[which], b[which] = plus, minus
            columns.append((np.asarray(fn(*a)) - np.asarray(fn(*b))) / (2 * step))
        return np.array(columns).T

    f, g, h = plant.f, plant.g, plant.h
    gz_inv = np.linalg.inv(jac(g, 1))
    A = jac(f, 0) - jac(f, 1) @ gz_inv @ jac(g, 0)
    B = jac(f, 2) - jac(f, 1) @ gz_inv @ jac(g, 2)
    C = jac(h, 0) - jac(h, 1) @ gz_inv @ jac(g, 0)
    D = jac(h, 2) - jac(h, 1) @ gz_inv @ jac(g, 2)
    return LinearModel(A, B, C, D, state_names=plant.state_names,
                       input_names=plant.input_names, output_names=plant.output_names)


def speed_stabiliser(gain=20.0, washout_s=2.0) -> LinearModel:
    """``x_sup = gain * s Tw / (1 + s Tw) * speed_deviation``: more series compensation while
    the rotor is fast raises the electrical power and brakes it (a textbook TCSC damping
    loop); the washout gives a feedthrough ``D = gain``."""
    return LinearModel([[-1 / washout_s]], [[1 / washout_s]], [[-gain]], [[gain]],
                       state_names=("washout",), input_names=("speed_deviation",),
                       output_names=("x_sup",), name="speed-stabiliser")


def simulator(**parameters) -> ScipyDaeSimulator:
    return ScipyDaeSimulator(parameters)


PULSE = [Event(1.0, {"mechanical_power": 1.01}, "Pm +1 %"), Event(1.1, {}, "Pm restored")]


@pytest.fixture(scope="module")
def smib():
    plant = SmibPlant()
    return plant, plant.equilibrium(OperatingPoint("base"))


@pytest.fixture(scope="module")
def smib_loaded():
    plant = SmibPlant({"load_p": 0.3, "load_q": 0.1, "mechanical_power": 0.9})
    return plant, plant.equilibrium(OperatingPoint("base"))


# --------------------------------------------------------------------------------------------
# Exact solutions
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["Radau", "BDF", "LSODA"])
def test_linear_dae_step_and_return_matches_matrix_exponential(method):
    plant = linear_dae(seed=1)
    eq = plant.equilibrium(OperatingPoint("op"))
    offset = np.array([0.5, -0.2, 0.1, 0.3])
    events = [Event(0.5, {"forcing_offset": offset.tolist()}), Event(1.5, {})]
    result = simulator(method=method, **TIGHT).simulate(plant, eq, None, events, 4.0)
    A, _, B_d, C, _ = eliminated(plant)
    exact = []
    for t in result.t:
        state = np.zeros(A.shape[0])
        if t > 0.5:
            state = affine_step(A, B_d, state, offset, min(t, 1.5) - 0.5)
        if t > 1.5:
            state = affine_step(A, B_d, state, np.zeros(4), t - 1.5)
        exact.append(state)
    exact = np.array(exact) + eq.x
    tolerance = 1e-6 if method != "LSODA" else 1e-5
    assert np.max(np.abs(result.x - exact)) < tolerance * np.max(np.abs(exact - eq.x))
    # outputs: C times the deviation (d enters f only, so no feedthrough from it)
    assert np.allclose(result.y, eq.y + (exact - eq.x) @ C.T, atol=1e-5)


def test_controller_with_feedthrough_closes_an_algebraic_loop_exactly():
    """``g`` and ``h`` depend on ``u`` and the controller has ``D``: the simulator must solve
    the loop; the exact answer comes from :func:`tcscframe.lti.loops.closed_loop`."""
    plant = linear_dae(seed=2)
    eq = plant.equilibrium(OperatingPoint("op", {"u": [0.2, -0.1]}))
    controller = LinearModel([[-1.0, 0.5], [0.0, -2.0]], [[1.0], [0.5]], [[0.3, -0.2]],
                             [[0.4]], input_names=("y1",), output_names=("u0",))
    offset = np.array([0.3, 0.0, -0.4, 0.2])
    events = [Event(0.2, {"forcing_offset": offset.tolist()})]
    result = simulator(**TIGHT).simulate(plant, eq, controller, events, 3.0)
    A, B, B_d, C, D = eliminated(plant)
    model = LinearModel(A, np.hstack([B, B_d]), C, np.hstack([D, np.zeros((2, 4))]),
                        input_names=("u0", "u1", "d0", "d1", "d2", "d3"),
                        output_names=plant.output_names)
    loop = closed_loop(model, controller)
    disturbance = np.r_[0.0, 0.0, offset]
    for index in (50, 150, 300):
        t = result.t[index]
        state = affine_step(loop.A, loop.B, np.zeros(6), disturbance, t - 0.2)
        assert np.allclose(result.x[index], eq.x + state[:4], atol=1e-7)
        assert np.allclose(result.xc[index], state[4:], atol=1e-7)
        assert np.allclose(result.y[index], eq.y + loop.C @ state + loop.D @ disturbance,
                           atol=1e-7)
        # the input as applied: u0 + Cc xc + Dc (y1 - y1_0)
        applied = eq.u[0] + controller.C @ state[4:] + controller.D @ (
            result.y[index, 1:2] - eq.y[1:2])
        assert result.u[index, 0] == pytest.approx(applied[0], abs=1e-9)
        assert result.u[index, 1] == pytest.approx(eq.u[1], abs=1e-12)


@pytest.mark.parametrize("jacobian", ["auto", "analytic", "finite-difference", "solver"])
def test_jacobian_sources_give_the_same_response(jacobian):
    plant = linear_dae(seed=3)
    eq = plant.equilibrium(OperatingPoint("op"))
    events = [Event(0.3, {"forcing_offset": [1.0, 0, 0, 0]})]
    reference = simulator(**TIGHT).simulate(plant, eq, None, events, 2.0)
    result = simulator(jacobian=jacobian, **TIGHT).simulate(plant, eq, None, events, 2.0)
    assert np.allclose(result.x, reference.x, atol=1e-7)


def test_state_jacobian_is_the_derivative_of_the_reduced_ode(smib):
    """dX'/dX from the partials and closed_loop equals central differences of the ODE that
    the integrator sees (Newton included), off the equilibrium and with the controller."""
    plant, eq = smib
    dae = ClosedLoopDae(plant, eq, speed_stabiliser(), algebraic_tolerance=1e-13)
    X = np.r_[eq.x, 0.0] + np.array([0.05, 0.002, 0.01, 0.001])
    jacobian = dae.state_jacobian(0.0, X)
    numerical = np.zeros_like(jacobian)
    for i in range(X.size):
        step = np.zeros(X.size)
        step[i] = 1e-6
        numerical[:, i] = (dae.rhs(0.0, X + step) - dae.rhs(0.0, X - step)) / 2e-6
    assert np.allclose(jacobian, numerical, rtol=1e-4, atol=1e-4 * np.max(np.abs(numerical)))


def test_warm_start_extrapolates_quadratically_from_well_spread_times(smib_loaded):
    """Between and just beyond three recorded solutions the warm start is their quadratic
    (exact for a quadratic trajectory); too far away, or from bunched times, it is the
    nearest solution as recorded."""
    plant, eq = smib_loaded
    dae = ClosedLoopDae(plant, eq, None)
    X0, w0 = np.asarray(eq.x, float), np.asarray(eq.z, float)
    dX, dw = np.linspace(1.0, 2.0, X0.size), np.linspace(-1.0, 3.0, w0.size)

    def path(t):  # a quadratic in time
        return X0 + (t + 3 * t ** 2) * dX, w0 + (2 * t - t ** 2) * dw

    for t in (0.0, 0.01, 0.03):
        dae._recent[t] = path(t)
    for t in (0.02, 0.05, 0.09):  # inside, and up to two spans beyond
        X, w, extrapolated = dae._warm_start(t)
        assert extrapolated
        assert np.allclose(X, path(t)[0], rtol=1e-12) and np.allclose(w, path(t)[1], rtol=1e-12)
    X, w, extrapolated = dae._warm_start(0.2)  # six spans beyond: the nearest, at 0.03
    assert not extrapolated and np.array_equal(X, path(0.03)[0])
    dae._recent = {t: path(t) for t in (0.0, 0.0299, 0.03)}  # bunched: no extrapolation
    assert not dae._warm_start(0.04)[2]


def test_a_failed_extrapolated_start_falls_back_to_the_nearest_solution(smib_loaded):
    plant, eq = smib_loaded
    dae = ClosedLoopDae(plant, eq, None, algebraic_tolerance=1e-12)
    x = np.asarray(eq.x, float) + np.array([0.02, 0.001, 0.0])  # off the rest point
    exact = dae.solve_algebraic(x, np.zeros(0))
    for t in (0.0, 0.01, 0.03):
        dae._recent[t] = (x.copy(), exact.copy())
    original, starts = dae._chord_newton, []

    def fails_once(w, *arguments):
        starts.append(w.copy())
        if len(starts) == 1:
            raise AlgebraicSolveError("diverged from the extrapolation")
        return original(w, *arguments)

    dae._chord_newton = fails_once
    dae._recent[0.01] = (x.copy(), exact + 1.0)  # spoils the quadratic, not the nearest
    solution = dae.solve_algebraic(x, np.zeros(0), 0.035)
    assert len(starts) == 2 and np.allclose(starts[1], exact)
    assert np.max(np.abs(plant.g(x, solution, eq.u))) <= 1e-12


# --------------------------------------------------------------------------------------------
# Flat start and the small-signal mode
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("closed", [False, True])
def test_flat_start_stays_in_equilibrium(smib_loaded, closed):
    plant, eq = smib_loaded
    result = simulator().simulate(plant, eq, speed_stabiliser() if closed else None, [], 5.0)
    assert np.max(np.abs(result.x - eq.x)) < 1e-10
    assert np.max(np.abs(result.y - eq.y)) < 1e-10
    assert np.max(np.abs(result.u - eq.u)) < 1e-12
    assert result.diagnostics["status"] == "completed"
    assert max(result.diagnostics["flat_start_residual"].values()) < 1e-12


def test_start_off_equilibrium_is_refused(smib):
    plant, eq = smib
    shifted = Equilibrium(eq.operating_point, eq.x + np.array([0.01, 0, 0]), eq.z, eq.u, eq.y)
    with pytest.raises(ModelError, match="not an equilibrium"):
        simulator().simulate(plant, shifted, None, [], 1.0)
    # ... unless the check is switched off, when it simply starts there
    result = simulator(equilibrium_tolerance=None).simulate(plant, shifted, None, [], 0.5)
    assert result.diagnostics["flat_start_residual"]["f"] > 1e-3


def test_small_disturbance_reproduces_the_analytic_swing_mode(smib):
    plant, eq = smib
    result = simulator().simulate(plant, eq, None, PULSE, 8.0)
    mode = dominant_mode(result.t, result.signal("p_line"), t_start=1.1)
    exact = plant.electromechanical_mode(eq)
    assert mode.frequency_hz == pytest.approx(exact.imag / (2 * np.pi), rel=1e-4)
    assert mode.damping_ratio == pytest.approx(float(damping_ratio(exact)), rel=1e-2)
    # the logarithmic decrement says the same, independently of the matrix pencil
    envelope = oscillation_envelope_decay(result.t, result.signal("speed_deviation"),
                                          t_start=1.1, final_value=0.0)
    assert envelope.decay_rate == pytest.approx(-exact.real, rel=2e-2)


def test_small_disturbance_matches_the_linearised_mode_with_load(smib_loaded):
    plant, eq = smib_loaded
    model = central_difference_model(plant, eq)
    poles = model.poles()
    swing = poles[np.argmax(poles.imag)]
    events = [Event(0.5, {"loads": {"L": {"p": 1.02, "q": 1.02}}}), Event(0.6, {"loads": {}})]
    result = simulator().simulate(plant, eq, None, events, 10.0)
    mode = dominant_mode(result.t, result.signal("p_line"), t_start=0.6)
    assert mode.frequency_hz == pytest.approx(swing.imag / (2 * np.pi), rel=1e-3)
    assert mode.damping_ratio == pytest.approx(float(damping_ratio(swing)), rel=2e-2)


# --------------------------------------------------------------------------------------------
# Closed loop versus open loop
# --------------------------------------------------------------------------------------------
def test_closed_loop_damps_the_oscillation_faster_than_the_open_loop(smib_loaded):
    plant, eq = smib_loaded
    controller = speed_stabiliser()
    run = simulator()
    open_loop = run.simulate(plant, eq, None, PULSE, 8.0)
    closed = run.simulate(plant, eq, controller, PULSE, 8.0)
    signal = "p_line"
    open_mode = dominant_mode(open_loop.t, open_loop.signal(signal), t_start=1.1)
    closed_mode = dominant_mode(closed.t, closed.signal(signal), t_start=1.1)
    # the closed loop's identified mode is the linear closed loop's swing mode
    loop = closed_loop(central_difference_model(plant, eq), controller)
    poles = loop.poles()
    swing = poles[np.argmin(np.abs(poles - closed_mode.eigenvalue))]
    assert closed_mode.eigenvalue == pytest.approx(swing, rel=5e-3)
    assert closed_mode.damping_ratio > 5 * open_mode.damping_ratio
    settle_open = settling_time(open_loop.t, open_loop.signal(signal), t_start=1.1,
                                final_value=eq.y[0])
    settle_closed = settling_time(closed.t, closed.signal(signal), t_start=1.1,
                                  final_value=eq.y[0])
    assert settle_closed < 6.0 < settle_open
    # and both come back to the same equilibrium
    assert closed.signal(signal)[-1] == pytest.approx(eq.y[0], abs=1e-4)
    assert np.allclose(closed.xc[0], 0.0)


# --------------------------------------------------------------------------------------------
# Limits
# --------------------------------------------------------------------------------------------
def test_tcsc_limits_and_input_clamp_hold_during_a_large_swing():
    plant = SmibPlant({"tcsc_min": 0.1, "tcsc_max": 0.3})
    eq = plant.equilibrium(OperatingPoint("base"))
    events = [Event(0.5, {"mechanical_power": 1.3}), Event(0.7, {})]
    aggressive = speed_stabiliser(gain=400.0)
    result = simulator(input_limits={"x_sup": (-0.15, 0.15)}).simulate(
        plant, eq, aggressive, events, 6.0)
    x_tcsc = result.signal("x_tcsc")
    # a non-windup limiter on an integrated state can overshoot by the local error only
    assert x_tcsc.min() >= 0.1 - 1e-6 and x_tcsc.max() <= 0.3 + 1e-6
    assert x_tcsc.max() == pytest.approx(0.3, abs=1e-6)  # the limit was reached
    assert result.u.min() >= -0.15 - 1e-12 and result.u.max() <= 0.15 + 1e-12
    assert np.isclose(np.abs(result.u), 0.15).any()  # and the clamp was active
    # no wind-up: one output step (10 ms = T) after the command falls back inside the
    # range, the state has left the limit
    command = plant.parameters.compensation + result.u[:, 0]
    inside = np.flatnonzero(command[:-1] < 0.3 - 0.02)
    assert np.all(x_tcsc[inside + 1] < 0.3 - 1e-3)
    inside = np.flatnonzero(command[:-1] > 0.1 + 0.02)
    assert np.all(x_tcsc[inside + 1] > 0.1 + 1e-3)


# --------------------------------------------------------------------------------------------
# Events and output grid
# --------------------------------------------------------------------------------------------
def test_events_are_sorted_applied_on_the_grid_and_restored(smib):
    plant, eq = smib
    result = simulator(output_step=0.05).simulate(plant, eq, None, PULSE[::-1], 4.0)
    assert np.allclose(np.diff(result.t), 0.05)
    assert result.t[-1] == pytest.approx(4.0)
    assert [e.time for e in result.events] == [1.0, 1.1]
    k = int(round(1.0 / 0.05))
    # states are continuous at the event; the speed accelerates only after it
    assert np.allclose(result.x[: k + 1], eq.x, atol=1e-12)
    assert result.x[k + 1, 1] > 0


def test_event_beyond_the_duration_is_ignored_and_reported(smib):
    plant, eq = smib
    result = simulator().simulate(plant, eq, None, [Event(5.0, {"mechanical_power": 2.0},
                                                           "late")], 1.0)
    assert result.diagnostics["events_ignored"] == [{"time": 5.0, "label": "late"}]
    assert np.max(np.abs(result.x - eq.x)) < 1e-10


def test_event_at_time_zero_applies_from_the_start(smib):
    plant, eq = smib
    result = simulator().simulate(plant, eq, None, [Event(0.0, {"mechanical_power": 1.01})],
                                  0.5)
    assert result.x[1, 1] > 0


@pytest.mark.parametrize("events, message", [
    ([Event(1.0, {}), Event(1.0, {"mechanical_power": 1.1})], "merge them"),
    ([Event(-1.0, {})], ">= 0"),
    (["not an event"], "Event"),
])
def test_bad_events_are_configuration_errors(smib, events, message):
    plant, eq = smib
    with pytest.raises(ConfigurationError, match=message):
        simulator().simulate(plant, eq, None, events, 2.0)


def test_changes_the_plant_rejects_fail_before_integrating(smib):
    plant, eq = smib
    with pytest.raises(ModelError, match="unknown changes"):
        simulator().simulate(plant, eq, None, [Event(1.0, {"voltage": 0.9})], 2.0)


class _FrozenPlant(Plant):
    """A trivial plant (x' = -x, no algebraic part) that does not support events."""

    name = "frozen"
    state_names, algebraic_names, input_names, output_names = ("x",), (), ("u",), ("y",)

    def f(self, x, z, u):
        return -x + u

    def g(self, x, z, u):
        return np.zeros(0)

    def h(self, x, z, u):
        return x

    def equilibrium(self, operating_point):
        return Equilibrium(operating_point, [0.0], [], [0.0], [0.0])


def test_plant_without_events_gets_a_clear_error_and_runs_without_them():
    plant = _FrozenPlant()
    eq = plant.equilibrium(OperatingPoint("op"))
    with pytest.raises(ModelError, match="does not support events"):
        simulator().simulate(plant, eq, None, [Event(0.1, {"anything": 1})], 1.0)
    result = simulator().simulate(plant, eq, None, [], 1.0)
    assert result.x.shape == (101, 1) and np.all(result.x == 0)


# --------------------------------------------------------------------------------------------
# Failures and bad input
# --------------------------------------------------------------------------------------------
class _FoldPlant(Plant):
    """``x' = -1``, ``0 = z^2 - x``: the algebraic equation loses its solution (a fold, like
    a voltage collapse) when ``x`` reaches 0, at ``t = 1``."""

    name = "fold"
    state_names, algebraic_names, input_names, output_names = ("x",), ("z",), ("u",), ("z",)

    def f(self, x, z, u):
        return np.array([-1.0])

    def g(self, x, z, u):
        return z ** 2 - x

    def h(self, x, z, u):
        return z

    def equilibrium(self, operating_point):
        raise ModelError("no equilibrium")


def test_failure_raises_or_truncates():
    plant = _FoldPlant()
    start = Equilibrium(OperatingPoint("op"), [1.0], [1.0], [0.0], [1.0])
    options = {"equilibrium_tolerance": None, "max_step": 0.01}
    with pytest.raises(ModelError, match=r"integration failed at t = (0\.9\d*|1) s"):
        simulator(**options).simulate(plant, start, None, [], 2.0)
    with pytest.warns(RuntimeWarning, match="integration failed"):
        result = simulator(on_failure="truncate", **options).simulate(plant, start, None, [],
                                                                       2.0)
    assert result.diagnostics["status"] == "failed"
    assert 0.9 < result.t[-1] <= 1.0
    # what was computed is right: z = sqrt(1 - t) (to the Newton tolerance on z^2 - x)
    before = result.t < 0.99
    assert np.allclose(result.y[before, 0], np.sqrt(1 - result.t[before]), atol=1e-6)


class _GrowthPlant(_FoldPlant):
    """``x' = x``, ``0 = z - x``: exponential growth from ``x(0) = 1``, ``x = e^t``."""

    name = "growth"

    def f(self, x, z, u):
        return np.array(x, float)

    def g(self, x, z, u):
        return z - x


def test_a_diverging_loop_is_stopped_by_the_guards():
    plant = _GrowthPlant()
    start = Equilibrium(OperatingPoint("op"), [1.0], [1.0], [0.0], [1.0])
    options = {"equilibrium_tolerance": None, "max_step": 0.01, "on_failure": "truncate"}
    with pytest.warns(RuntimeWarning, match="state x deviates"):
        result = simulator(divergence_limit=10.0, **options).simulate(plant, start, None, [],
                                                                        60.0)
    # |x - 1| = e^t - 1 passes 10 at t = ln 11 = 2.398 s (within one 0.01 s step)
    assert result.diagnostics["status"] == "failed"
    assert np.log(11.0) - 0.02 < result.t[-1] <= np.log(11.0) + 0.01
    with pytest.raises(ModelError, match="max_wall_time"):
        simulator(max_wall_time=1e-9, divergence_limit=None,
                  equilibrium_tolerance=None).simulate(plant, start, None, [], 60.0)


def test_bad_input_gets_clear_errors(smib):
    plant, eq = smib
    with pytest.raises(ConfigurationError, match="duration"):
        simulator().simulate(plant, eq, None, [], 0.0)
    wrong = speed_stabiliser().replace(input_names=("rotor_speed",))
    with pytest.raises(ConfigurationError, match="rotor_speed"):
        simulator().simulate(plant, eq, wrong, [], 1.0)
    wrong = speed_stabiliser().replace(output_names=("x_ref",))
    with pytest.raises(ConfigurationError, match="x_ref"):
        simulator().simulate(plant, eq, wrong, [], 1.0)
    short = Equilibrium(eq.operating_point, eq.x[:2], eq.z, eq.u, eq.y)
    with pytest.raises(ModelError, match="shape"):
        simulator().simulate(plant, short, None, [], 1.0)
    with pytest.raises(ConfigurationError, match="not an input"):
        simulator(input_limits={"x_ref": (0, 1)}).simulate(plant, eq, None, [], 1.0)
    with pytest.raises(ConfigurationError, match="low < high"):
        simulator(input_limits={"x_sup": (1, 0)}).simulate(plant, eq, None, [], 1.0)
    with pytest.raises(ConfigurationError, match="no analytic"):
        simulator(jacobian="analytic").simulate(plant, eq, None, [], 1.0)


def test_registered_with_strict_parameters(registry):
    assert registry.get("simulator", "scipy-dae") is ScipyDaeSimulator
    with pytest.raises(ConfigurationError, match="rtoll"):
        registry.create("simulator", "scipy-dae", {"rtoll": 1e-3})
    with pytest.raises(ConfigurationError):
        registry.create("simulator", "scipy-dae", {"method": "RK45"})


def test_the_report_says_when_a_simulation_stopped_early():
    from types import SimpleNamespace

    from tcscframe import record as rec
    from tcscframe.report.document import Report
    from tcscframe.report.content import _simulation

    outputs = {"Ptie": {"max_abs_deviation": 0.2, "final_deviation": 0.1,
                        "settling_time_s": None}}
    simulation = rec.Simulation.model_validate({
        "duration_s": 15.0, "events": [], "settling_band": 0.05,
        "arrays": {"run0": "open loop", "run1": "closed loop (full)"}, "runs": {
            "open loop": {"diagnostics": {"status": "completed"}, "outputs": outputs},
            "closed loop (full)": {"diagnostics": {"status": "failed", "message": "integration "
                                                   "failed at t = 2.016 s: wall time exceeded"},
                                   "outputs": outputs}}})
    result = SimpleNamespace(simulation=simulation)   # the part of the record it reads
    report = Report("t")
    _simulation(report, result, {})
    text = report.markdown()
    assert "WARNING: the closed loop (full) simulation stopped early" in text
    assert "t = 2.016 s" in text
    assert "open loop simulation stopped" not in text
