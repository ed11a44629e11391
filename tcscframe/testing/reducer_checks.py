"""Conformance checks of a reducer (``Reducer.reduce`` / ``reduce_in_loop``).

The numbers come from sources independent of the reducer: Glover's (1984) bound
``||G - Gr||_inf <= 2 sum sigma_discarded`` for reducers that declare ``has_error_bound``, with
the Hankel singular values from SciPy's Lyapunov solver
(:func:`~tcscframe.testing.systems.hankel_singular_values`); a dense frequency sweep of the
error (independent of the Hamiltonian H-infinity algorithm); the DC gain ``D - C A^-1 B`` for
reducers that declare ``preserves_dc_gain``; the poles of the controller's unstable part; and
the small-gain theorem for the plants of loop-aware reducers.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigurationError, ReductionError
from ..lti.loops import closed_loop
from ..lti.norms import hinf_norm
from ..reduction.core import reduce_controller, stable_unstable_split
from ..types import ReductionResult
from .common import CheckSkipped, check_declared_metadata, instances
from .systems import (dc_gain, hankel_singular_values, random_stable, sweep_error,
                      small_gain_plants, with_unstable_part)

#: ``(states, inputs, outputs, seed)`` of the stable controllers every check reduces
CASES = ((6, 1, 1, 0), (8, 2, 1, 1), (10, 1, 2, 2), (12, 2, 2, 3))


def _reducers(name, registry, workdir):
    return instances(registry, "reducer", name, workdir)


def _reduce(reducer, controller, order, plants=None):
    """Plain reduce, or in the loop (with small-gain plants) for a reducer that needs plants."""
    if reducer.needs_plants:
        plants = plants if plants is not None else small_gain_plants(controller)
    return reduce_controller(reducer, controller, order, plants)


def _reductions(name, registry, workdir):
    """``(controller, order, result)`` for every case at orders 1, n/2 and n - 1."""
    for reducer in _reducers(name, registry, workdir):
        for n, m, p, seed in CASES:
            controller = random_stable(n, m, p, seed)
            for order in (1, n // 2, n - 1):
                yield reducer, controller, order, _reduce(reducer, controller, order)


def check_reducer_metadata(name, registry, workdir):
    """A summary; a licence note when a required module is GPL; unknown parameters are a
    :class:`~tcscframe.errors.ConfigurationError`."""
    check_declared_metadata(registry, "reducer", name)
    try:
        registry.create("reducer", name, {"no_such_option": 1})
    except ConfigurationError:
        return
    raise AssertionError("an unknown parameter was accepted")


def check_reducer_order_and_signals(name, registry, workdir):
    """The result has the requested order, the controller's inputs and outputs, its own method
    name, the original order, and its Hankel singular values (one per state, decreasing)."""
    for _reducer, controller, order, result in _reductions(name, registry, workdir):
        n = controller.n_states
        assert isinstance(result, ReductionResult), type(result)
        assert result.method == name, result.method
        assert result.order == order == result.controller.n_states, (order, result.order)
        assert result.original_order == n and result.unstable_order == 0
        assert result.controller.input_names == controller.input_names
        assert result.controller.output_names == controller.output_names
        sigma = result.hankel_singular_values
        assert sigma.size == n and np.all(np.diff(sigma) <= 1e-12 * sigma[0]), sigma


def check_reducer_stable_stays_stable(name, registry, workdir):
    """A stable controller gives a stable reduced controller."""
    for _reducer, controller, order, result in _reductions(name, registry, workdir):
        poles = result.controller.poles()
        assert np.all(poles.real < 0), f"order {order} of {controller.name}: poles {poles}"


def check_reducer_reports_its_error(name, registry, workdir):
    """``hinf_error`` is the H-infinity norm of ``K - Kr``: never below a dense sweep of it,
    and within 5 % of it."""
    for _reducer, controller, order, result in _reductions(name, registry, workdir):
        measured = sweep_error(controller, result.controller)
        assert result.hinf_error >= measured * (1 - 1e-6), (order, result.hinf_error, measured)
        assert result.hinf_error <= measured * 1.05 + 1e-9, (order, result.hinf_error, measured)


def check_reducer_error_bound(name, registry, workdir):
    """For a reducer that declares ``has_error_bound``: ``error_bound`` is
    ``2 sum sigma_discarded`` of Hankel singular values computed here with SciPy, and the
    H-infinity error lies within it (Glover 1984)."""
    if not registry.get("reducer", name).has_error_bound:
        raise CheckSkipped("declares no a priori error bound (has_error_bound = False)")
    for _reducer, controller, order, result in _reductions(name, registry, workdir):
        sigma = hankel_singular_values(controller)
        bound = 2.0 * float(np.sum(sigma[order:]))
        assert result.error_bound is not None, "has_error_bound but error_bound is None"
        assert abs(result.error_bound - bound) <= 1e-6 * bound + 1e-9 * sigma[0], (
            f"order {order}: error_bound {result.error_bound:.6g}, 2 sum sigma_discarded "
            f"{bound:.6g}")
        # the reported error is held to a dense sweep by ``reports_its_error``
        assert result.hinf_error <= bound + 1e-6 * bound + 1e-10 * sigma[0], (
            order, result.hinf_error, bound)


def check_reducer_full_order_is_exact(name, registry, workdir):
    """Reducing to the controller's own order changes nothing."""
    controller = random_stable(7, 1, 1, 11)
    for reducer in _reducers(name, registry, workdir):
        result = _reduce(reducer, controller, 7)
        assert result.hinf_error <= 1e-7 * hinf_norm(controller), result.hinf_error
        assert sweep_error(controller, result.controller) <= 1e-7 * hinf_norm(controller)


def check_reducer_dc_gain(name, registry, workdir):
    """For a reducer that declares ``preserves_dc_gain`` (residualisation): ``Kr(0) = K(0)``,
    for stable controllers and for one with an unstable part kept."""
    if not registry.get("reducer", name).preserves_dc_gain:
        raise CheckSkipped("does not declare preserves_dc_gain")
    for reducer in _reducers(name, registry, workdir):
        for n, m, p, seed in CASES:
            stable = random_stable(n, m, p, seed)
            for controller in (stable, with_unstable_part(stable, [0.5 + 1.0j], 3)):
                for order in range(controller.n_states - n, controller.n_states):
                    if order < 1:
                        continue
                    result = _reduce(reducer, controller, order)
                    expected = dc_gain(controller)
                    np.testing.assert_allclose(dc_gain(result.controller), expected, rtol=1e-8,
                                               atol=1e-10 * np.abs(expected).max(),
                                               err_msg=f"order {order} of {controller.name}")


def check_reducer_unstable_part_kept(name, registry, workdir):
    """An unstable part (real, complex, on the imaginary axis) is kept with its poles, the
    error stays finite (and within a declared bound), and an order below it is a
    :class:`~tcscframe.errors.ReductionError`. A loop-aware reducer refuses plants that do not
    stabilise the controller's loop, saying so."""
    stable = random_stable(8, 1, 1, 21)
    for reducer in _reducers(name, registry, workdir):
        for unstable_poles in ([0.5], [0.2 + 1.5j], [2.0j, 3.0]):
            controller = with_unstable_part(stable, [complex(p) for p in unstable_poles], 5)
            expected = stable_unstable_split(controller).kept
            kept = expected.n_states
            assert kept == sum(2 if complex(p).imag else 1 for p in unstable_poles)
            if reducer.needs_plants:
                # plants too small to move the controller's unstable poles: the loop stays
                # unstable and closed-loop weights do not exist
                try:
                    reduce_controller(reducer, controller, kept + 2, small_gain_plants(stable))
                except ReductionError as exc:
                    assert "stabilise" in str(exc), str(exc)
                    continue
                raise AssertionError("plants that leave the loop unstable were accepted")
            for order in (kept, kept + 2, kept + 5):
                result = _reduce(reducer, controller, order)
                assert result.unstable_order == kept and result.order == order
                reduced_poles = result.controller.poles()
                for pole in expected.poles():
                    assert np.min(np.abs(reduced_poles - pole)) <= 1e-7 * max(1.0, abs(pole)), (
                        f"unstable pole {pole} not kept at order {order}")
                # the kept part cancels in K - Kr: the error is finite and within the bound
                assert np.isfinite(result.hinf_error)
                if result.error_bound is not None:
                    assert result.hinf_error <= result.error_bound * (1 + 1e-6) + 1e-9
            if kept > 1:
                try:
                    reducer.reduce(controller, kept - 1)
                except ReductionError as exc:
                    assert "kept unchanged" in str(exc), str(exc)
                else:
                    raise AssertionError(f"order {kept - 1} below the unstable part accepted")


def check_reducer_bad_orders(name, registry, workdir):
    """An order outside ``1..n`` or not an integer is a ReductionError naming the order."""
    controller = random_stable(6, 1, 1, 4)
    for reducer in _reducers(name, registry, workdir):
        for order in (0, -1, 7, 2.5, True, "3"):
            try:
                _reduce(reducer, controller, order)
            except ReductionError as exc:
                assert "order" in str(exc), str(exc)
            else:
                raise AssertionError(f"order {order!r} was accepted")


def check_reducer_in_loop(name, registry, workdir):
    """The ``reduce_in_loop`` contract: with plants the full controller stabilises it returns
    a stable controller of the requested order and signals whose loops with those plants are
    stable (the small-gain theorem, since the error is below ``||K||``); a reducer that
    declares ``needs_plants`` refuses plain ``reduce`` and an empty plant list with a
    ReductionError; any other also reduces without plants (plain ``reduce``)."""
    for reducer in _reducers(name, registry, workdir):
        for n, m, p, seed in CASES[:2]:
            controller = random_stable(n, m, p, seed)
            plants = small_gain_plants(controller)
            order = n // 2
            result = reducer.reduce_in_loop(controller, order, plants)
            assert result.order == order == result.controller.n_states
            assert result.controller.input_names == controller.input_names
            assert result.controller.output_names == controller.output_names
            assert np.all(result.controller.poles().real < 0)
            if result.hinf_error < hinf_norm(controller):
                for plant in plants:
                    assert np.all(closed_loop(plant, result.controller).poles().real < 0)
            if reducer.needs_plants:
                for call in (lambda: reducer.reduce(controller, order),
                             lambda: reducer.reduce_in_loop(controller, order, ())):
                    try:
                        call()
                    except ReductionError:
                        continue
                    raise AssertionError("needs_plants, yet reduced without plants")
            else:
                plain = reducer.reduce(controller, order)
                assert plain.order == order
                assert plain.controller.input_names == controller.input_names


#: The reducer checks under the names ``known_failures`` refers to.
REDUCER_CHECKS = {
    "metadata": check_reducer_metadata,
    "order_and_signals": check_reducer_order_and_signals,
    "stable_stays_stable": check_reducer_stable_stays_stable,
    "reports_its_error": check_reducer_reports_its_error,
    "error_bound": check_reducer_error_bound,
    "full_order_is_exact": check_reducer_full_order_is_exact,
    "dc_gain": check_reducer_dc_gain,
    "unstable_part_kept": check_reducer_unstable_part_kept,
    "bad_orders": check_reducer_bad_orders,
    "in_loop": check_reducer_in_loop,
}

__all__ = [
    "check_reducer_metadata", "check_reducer_order_and_signals",
    "check_reducer_stable_stays_stable", "check_reducer_reports_its_error",
    "check_reducer_error_bound", "check_reducer_full_order_is_exact", "check_reducer_dc_gain",
    "check_reducer_unstable_part_kept", "check_reducer_bad_orders", "check_reducer_in_loop",
    "REDUCER_CHECKS",
]
