"""The shipped checks of reducers, simulators and solver backends fail on plugins with a known
fault: each faulty plugin below is a correct built-in with one thing broken, registered as a
third party would (``Registry.discover([module])``), and the check of that property must say
FAILED while the ones it does not touch pass."""

from __future__ import annotations

import dataclasses
import types

import pytest

from tcscframe import hookimpl
from tcscframe.registry import Registry
from tcscframe.testing import check_plugin
from tcscframe.types import Event, SolverStatus

from tcscframe_reduction.reducers import BalancedTruncation
from tcscframe_simulation.simulator import ScipyDaeSimulator
from tcscframe_solvers.backends import IpmBackend


class HalvedBound(BalancedTruncation):
    """Reports half of Glover's bound."""

    name = "halved-bound"

    def reduce(self, controller, order):
        result = super().reduce(controller, order)
        return dataclasses.replace(result, error_bound=0.5 * result.error_bound)


class LateEvents(ScipyDaeSimulator):
    """Applies every event 0.05 s late."""

    name = "late-events"

    def simulate(self, plant, equilibrium, controller, events, duration):
        late = [Event(e.time + 0.05, e.changes, e.label) for e in events]
        return super().simulate(plant, equilibrium, controller, late, duration)


class OptimisticBackend(IpmBackend):
    """Calls every solve of ``solve_lmi`` optimal."""

    name = "optimistic"

    def solve_lmi(self, problem, *, verbose=False):
        x, report = super().solve_lmi(problem, verbose=verbose)
        return x, dataclasses.replace(report, status=SolverStatus.OPTIMAL)


@pytest.fixture(scope="module")
def faulty():
    module = types.ModuleType("faulty_plugins")
    module.tcsc_register_reducers = hookimpl(lambda: [HalvedBound])
    module.tcsc_register_simulators = hookimpl(lambda: [LateEvents])
    module.tcsc_register_solver_backends = hookimpl(lambda: [OptimisticBackend])
    return Registry.discover([module], autoload=False)


def _failed(outcomes):
    return {check for check, outcome in outcomes.items() if outcome.startswith("FAILED")}


def test_a_wrong_error_bound_fails_the_bound_checks(faulty, tmp_path):
    outcomes = check_plugin("reducer", "halved-bound", faulty, tmp_path)
    # the two checks that hold the reported bound (the second on controllers with a kept
    # unstable part); the others pass
    assert _failed(outcomes) == {"error_bound", "unstable_part_kept"}, outcomes


def test_late_events_fail_the_event_checks(faulty, tmp_path):
    outcomes = check_plugin("simulator", "late-events", faulty, tmp_path)
    assert {"event_at_its_time", "step_and_return",
            "small_disturbance_is_linear"} <= _failed(outcomes), outcomes
    assert outcomes["rest_and_form"] == "passed" and outcomes["bad_duration"] == "passed"


def test_a_backend_that_calls_everything_optimal_fails(faulty, tmp_path):
    outcomes = check_plugin("solver backend", "optimistic", faulty, tmp_path)
    assert {"infeasible", "wall_time_limit", "iteration_limit"} <= _failed(outcomes), outcomes
    assert outcomes["lyapunov_optimum"] == "passed", outcomes
