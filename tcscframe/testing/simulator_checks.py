"""Conformance checks of a simulator (``Simulator.simulate``), against answers written
independently of any simulator: the matrix exponential of a linear DAE
(:class:`~tcscframe.testing.plants.LinearDaePlant`), the closed loop of
:func:`tcscframe.lti.loops.closed_loop`, and the closed-form linearisation of a nonlinear
classical machine (:class:`~tcscframe.testing.plants.SwingPlant`).

Default integrator tolerances differ between simulators: the checks allow ``1e-4`` relative
error (:data:`RELATIVE`), far below what a wrong event time, sign or signal order gives.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigurationError
from ..lti.loops import closed_loop
from ..types import Event, LinearModel, OperatingPoint
from .common import check_declared_metadata, instances
from .plants import SwingPlant, affine_step, eliminated, linear_dae

#: relative accuracy asked of a simulator at its default tolerances
RELATIVE = 1e-4
#: the forcing step of the step-and-return checks and its times (s); 0.4 and 1.03 lie between
#: the samples of a 0.01 s or 0.05 s output grid, so a simulator that moves an event to a
#: sample is caught
STEP = np.array([0.0, 1.0, 0.0, -0.5])
STEP_ON, STEP_OFF = 0.405, 1.033


def _linear_case():
    plant = linear_dae(seed=5)
    return plant, plant.equilibrium(OperatingPoint("op", {"u": [0.1, 0.0]}))


def _exact_step_and_return(plant, t):
    """Deviation of the states from the equilibrium at times ``t`` under the forcing step
    ``STEP`` on ``[STEP_ON, STEP_OFF)`` (matrix exponential)."""
    A, _, B_d, _, _ = eliminated(plant)
    out = np.zeros((len(t), A.shape[0]))
    for k, time in enumerate(t):
        state = np.zeros(A.shape[0])
        if time > STEP_ON:
            state = affine_step(A, B_d, state, STEP, min(time, STEP_OFF) - STEP_ON)
        if time > STEP_OFF:
            state = affine_step(A, B_d, state, np.zeros_like(STEP), time - STEP_OFF)
        out[k] = state
    return out


def _step_and_return(simulator, plant, eq, duration=3.0):
    events = [Event(STEP_ON, {"forcing_offset": STEP.tolist()}), Event(STEP_OFF, {})]
    return simulator.simulate(plant, eq, None, events, duration)


def check_simulator_metadata(name, registry, workdir):
    """A summary; a licence note when a required module is GPL."""
    check_declared_metadata(registry, "simulator", name)


def check_simulator_rest_and_form(name, registry, workdir):
    """Started at its equilibrium without controller or events a plant stays there; the result
    spans ``[0, duration]`` on increasing times with arrays of the plant's sizes."""
    plant, eq = _linear_case()
    for simulator in instances(registry, "simulator", name, workdir):
        result = simulator.simulate(plant, eq, None, [], 2.0)
        k = result.t.size
        assert result.t[0] == 0.0 and abs(result.t[-1] - 2.0) < 1e-9, (result.t[0], result.t[-1])
        assert np.all(np.diff(result.t) > 0), "times must increase"
        assert result.x.shape == (k, 4) and result.y.shape == (k, 2), (result.x.shape,
                                                                       result.y.shape)
        assert result.u.shape == (k, 2) and result.xc.shape == (k, 0), (result.u.shape,
                                                                        result.xc.shape)
        np.testing.assert_allclose(result.x, np.broadcast_to(eq.x, result.x.shape), atol=1e-9)
        np.testing.assert_allclose(result.y, np.broadcast_to(eq.y, result.y.shape), atol=1e-9)
        np.testing.assert_allclose(result.u, np.broadcast_to(eq.u, result.u.shape))


def check_simulator_named_signals(name, registry, workdir):
    """The result names its columns with the plant's state, output and input names, in the
    plant's order, and each named output is that output: ``y = C x + D u`` of the plant with
    ``z`` eliminated, recomputed here from the returned states and inputs."""
    plant, eq = _linear_case()
    _, _, _, C, D = eliminated(plant)
    for simulator in instances(registry, "simulator", name, workdir):
        result = _step_and_return(simulator, plant, eq)
        assert tuple(result.state_names) == tuple(plant.state_names), result.state_names
        assert tuple(result.output_names) == tuple(plant.output_names), result.output_names
        assert tuple(result.input_names) == tuple(plant.input_names), result.input_names
        expected = eq.y + (result.x - eq.x) @ C.T + (result.u - eq.u) @ D.T
        scale = np.max(np.abs(expected - eq.y))
        for k, output in enumerate(plant.output_names):
            np.testing.assert_allclose(result.signal(output), expected[:, k],
                                       atol=RELATIVE * scale, err_msg=output)


def check_simulator_event_at_its_time(name, registry, workdir):
    """Nothing moves before an event's time; right after it the response is the exact one
    started at that time (not at a neighbouring output sample)."""
    plant, eq = _linear_case()
    for simulator in instances(registry, "simulator", name, workdir):
        result = _step_and_return(simulator, plant, eq, duration=1.0)
        before = result.t <= STEP_ON
        assert np.any(before) and np.any(~before)
        np.testing.assert_allclose(result.x[before], np.broadcast_to(eq.x, result.x[before].shape),
                                   atol=1e-9, err_msg="the plant moved before the event")
        soon = (result.t > STEP_ON) & (result.t < STEP_ON + 0.1)
        assert np.any(soon), "no sample within 0.1 s after the event"
        exact = _exact_step_and_return(plant, result.t[soon])
        np.testing.assert_allclose(result.x[soon] - eq.x, exact, rtol=RELATIVE,
                                   atol=RELATIVE * np.max(np.abs(exact)))


def check_simulator_step_and_return(name, registry, workdir):
    """A forcing step and its return (an event with no changes restores the starting plant)
    follow the matrix exponential of the linear DAE."""
    plant, eq = _linear_case()
    for simulator in instances(registry, "simulator", name, workdir):
        result = _step_and_return(simulator, plant, eq)
        every = slice(0, None, 5)  # a sample in five: the exact solution is two expm each
        exact = _exact_step_and_return(plant, result.t[every])
        np.testing.assert_allclose(result.x[every] - eq.x, exact, rtol=RELATIVE,
                                   atol=RELATIVE * 0.5)
        # back at rest: the return event restored the base plant
        assert np.max(np.abs(result.x[-1] - eq.x)) < 0.2 * np.max(np.abs(exact))


def check_simulator_reproducible(name, registry, workdir):
    """Two runs of one simulation give the same result."""
    plant, eq = _linear_case()
    for simulator in instances(registry, "simulator", name, workdir):
        first = _step_and_return(simulator, plant, eq, duration=1.5)
        again = _step_and_return(simulator, plant, eq, duration=1.5)
        np.testing.assert_array_equal(first.t, again.t)
        for field in ("x", "y", "u", "xc"):
            np.testing.assert_allclose(getattr(first, field), getattr(again, field),
                                       rtol=1e-12, atol=1e-14, err_msg=field)


def check_simulator_controller_in_the_loop(name, registry, workdir):
    """A controller reads the named plant outputs' deviations and adds its outputs to the named
    inputs (positive feedback): the states, controller states and applied input match the
    closed loop of :func:`~tcscframe.lti.loops.closed_loop`, integrated exactly."""
    plant, eq = _linear_case()
    controller = LinearModel([[-2.0]], [[1.0]], [[0.5]], [[0.0]], state_names=("k",),
                             input_names=("y0",), output_names=("u1",))
    offset = np.array([0.5, 0.0, 0.0, 0.0])
    A, B, B_d, C, D = eliminated(plant)
    model = LinearModel(A, np.hstack([B, B_d]), C, np.hstack([D, np.zeros((2, 4))]),
                        input_names=("u0", "u1", "d0", "d1", "d2", "d3"),
                        output_names=plant.output_names)
    loop = closed_loop(model, controller)
    for simulator in instances(registry, "simulator", name, workdir):
        result = simulator.simulate(plant, eq, controller,
                                    [Event(0.0, {"forcing_offset": offset.tolist()})], 2.0)
        final = affine_step(loop.A, loop.B, np.zeros(5), np.r_[0.0, 0.0, offset], result.t[-1])
        np.testing.assert_allclose(result.x[-1] - eq.x, final[:4], atol=1e-5)
        np.testing.assert_allclose(result.xc[-1], final[4:], atol=1e-5)
        assert abs(result.u[-1, 1] - (eq.u[1] + 0.5 * final[4])) < 1e-5
        np.testing.assert_allclose(result.u[:, 0], eq.u[0], atol=1e-12,
                                   err_msg="an input the controller does not drive moved")


def check_simulator_small_disturbance_is_linear(name, registry, workdir):
    """A small step of mechanical power (0.1 % of Pm) on a nonlinear classical machine follows
    the machine's linearisation, written in closed form, to 1 % of the swing of each state and
    output."""
    plant = SwingPlant()
    eq = plant.equilibrium(OperatingPoint("swing"))
    model = plant.linear_model(eq)
    step, on = 1e-3 * plant.parameters.mechanical_power_pu, 0.2
    for simulator in instances(registry, "simulator", name, workdir):
        result = simulator.simulate(plant, eq, None,
                                    [Event(on, {"mechanical_power_offset": step})], 3.0)
        linear = np.array([affine_step(model.A, model.B, np.zeros(2), np.array([step]),
                                       max(t - on, 0.0)) for t in result.t])
        deviation = result.x - eq.x
        swing = np.max(np.abs(linear), axis=0)
        assert np.all(swing > 0)
        # each state and output to 1 % of its own swing (the nonlinearity is ~0.05 % here;
        # a 5 % error of the synchronising torque gives ~30 %)
        worst = np.max(np.abs(deviation - linear), axis=0) / swing
        assert np.all(worst < 1e-2), f"states off the linear response by {worst} of the swing"
        expected_y = linear @ model.C.T
        worst = (np.max(np.abs(result.y - eq.y - expected_y), axis=0)
                 / np.max(np.abs(expected_y), axis=0))
        assert np.all(worst < 1e-2), f"outputs off the linear response by {worst} of the swing"


def check_simulator_bad_duration(name, registry, workdir):
    """A duration that is zero, negative or NaN is a
    :class:`~tcscframe.errors.ConfigurationError`."""
    plant, eq = _linear_case()
    for simulator in instances(registry, "simulator", name, workdir):
        for duration in (0.0, -1.0, float("nan")):
            try:
                simulator.simulate(plant, eq, None, [], duration)
            except ConfigurationError:
                continue
            raise AssertionError(f"duration {duration} was accepted")


#: The simulator checks under the names ``known_failures`` refers to.
SIMULATOR_CHECKS = {
    "metadata": check_simulator_metadata,
    "rest_and_form": check_simulator_rest_and_form,
    "named_signals": check_simulator_named_signals,
    "event_at_its_time": check_simulator_event_at_its_time,
    "step_and_return": check_simulator_step_and_return,
    "reproducible": check_simulator_reproducible,
    "controller_in_the_loop": check_simulator_controller_in_the_loop,
    "small_disturbance_is_linear": check_simulator_small_disturbance_is_linear,
    "bad_duration": check_simulator_bad_duration,
}

__all__ = [
    "check_simulator_metadata", "check_simulator_rest_and_form",
    "check_simulator_named_signals", "check_simulator_event_at_its_time",
    "check_simulator_step_and_return", "check_simulator_reproducible",
    "check_simulator_controller_in_the_loop", "check_simulator_small_disturbance_is_linear",
    "check_simulator_bad_duration", "SIMULATOR_CHECKS",
]
