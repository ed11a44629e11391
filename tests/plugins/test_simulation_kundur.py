"""The ``scipy-dae`` simulator on the Kundur two-area plant (skipped when it is not installed).

- flat runs of the design (G3 as infinite bus) and full (four machines) variants;
- a small load pulse whose ring-down shows the linear model's inter-area mode (eigenvalues of
  the ``analytic`` lineariser, classified by :mod:`tcscframe.analysis.modal`);
- the paper's disturbance (both loads +10 % at 2 s, removed at 2.5 s) open loop and closed
  loop, with a hand-tuned tie-line-power-rate controller (whose small-signal ring-down must
  also match its linear closed loop) and with a ``dstab-lmi`` controller (skipped while that
  synthesiser is not registered).
"""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.analysis.identification import dominant_mode, settling_time
from tcscframe.registry import get_registry
from tcscframe.types import Event, LinearModel, OperatingPoint, Specification

PLANT = "kundur-two-area"
pytestmark = pytest.mark.skipif(PLANT not in get_registry().names("plant"),
                                reason=f"plant {PLANT!r} is not registered")

BOTH = ("L7", "L9")


def load_pulse(scale, start, stop):
    up = {"loads": {name: {"p": scale, "q": scale} for name in BOTH}}
    return [Event(start, up, f"both loads x{scale}"), Event(stop, {"loads": {}}, "restored")]


@pytest.fixture(scope="module")
def kundur():
    registry = get_registry()
    cache = {}

    def get(variant, **extra):
        key = (variant, tuple(sorted(extra.items())))
        if key not in cache:
            plant = registry.create("plant", PLANT, {"variant": variant,
                                                     "outputs": ["Ptie_washout", "Ptie"],
                                                     **extra})
            cache[key] = (plant, plant.equilibrium(OperatingPoint("base")))
        return cache[key]

    return get


def simulate(plant, equilibrium, controller=None, events=(), duration=1.0, **parameters):
    simulator = get_registry().create("simulator", "scipy-dae", parameters)
    return simulator.simulate(plant, equilibrium, controller, list(events), duration)


@pytest.mark.parametrize("variant", ["design", "full"])
def test_flat_run(kundur, variant):
    plant, eq = kundur(variant)
    result = simulate(plant, eq, duration=2.0)
    assert result.diagnostics["status"] == "completed"
    assert max(result.diagnostics["flat_start_residual"].values()) < 1e-8
    assert np.max(np.abs(result.x - eq.x)) < 1e-8
    assert np.max(np.abs(result.y - eq.y)) < 1e-8


def inter_area_mode(plant, eq):
    from tcscframe.analysis.modal import electromechanical_modes

    model = get_registry().create("lineariser", "analytic").linearise(plant, eq)
    modes = [m for m in electromechanical_modes(model) if m.kind == "inter-area"]
    assert modes, "the linear model has no inter-area mode"
    return min(modes, key=lambda m: m.damping_ratio)


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["design", "full"])
def test_small_load_pulse_shows_the_linear_inter_area_mode(kundur, variant):
    plant, eq = kundur(variant)
    linear = inter_area_mode(plant, eq)
    result = simulate(plant, eq, events=load_pulse(1.01, 1.0, 1.2), duration=12.0)
    mode = dominant_mode(result.t, result.signal("Ptie"), t_start=1.5,
                         min_frequency_hz=0.1, max_frequency_hz=2.0)
    assert mode.frequency_hz == pytest.approx(linear.frequency_hz, rel=5e-3)
    assert mode.damping_ratio == pytest.approx(linear.damping_ratio, abs=2e-3)
    assert mode.residual < 0.05


def tie_line_rate_controller(gain=0.002, filter_s=0.1) -> LinearModel:
    """``Xsup = gain s / (1 + filter_s s) * Ptie_washout``: the rate of the tie-line power is in
    phase with the inter-area speed difference, so this is a damping loop; the gain comes from
    a root locus of the full model's linearisation at the base case (inter-area damping ratio
    14 %, every pole at 9.7 % or better; the fastest modes go unstable at 2.5 times the gain)."""
    return LinearModel([[-1 / filter_s]], [[1 / filter_s]], [[-gain / filter_s]],
                       [[gain / filter_s]], state_names=("rate",),
                       input_names=("Ptie_washout",), output_names=("Xsup",),
                       name="tie-line-rate")


@pytest.mark.slow
def test_hand_tuned_controller_matches_its_linear_closed_loop_and_damps_the_paper_pulse(
        kundur):
    from tcscframe.lti.loops import closed_loop
    from tcscframe.analysis.modal import electromechanical_modes

    plant, eq = kundur("full", tcsc_limits=(0.9, 1.1))
    controller = tie_line_rate_controller()
    model = get_registry().create("lineariser", "analytic").linearise(plant, eq)
    loop = closed_loop(model, controller).replace(metadata=model.metadata)
    linear = [m for m in electromechanical_modes(loop) if m.kind == "inter-area"][0]
    # small pulse: the ring-down is the linear closed loop's inter-area mode
    small = simulate(plant, eq, controller, load_pulse(1.01, 1.0, 1.2), 10.0)
    mode = dominant_mode(small.t, small.signal("Ptie"), t_start=1.5, min_frequency_hz=0.1,
                         max_frequency_hz=2.0)
    assert mode.frequency_hz == pytest.approx(linear.frequency_hz, rel=1e-2)
    assert mode.damping_ratio == pytest.approx(linear.damping_ratio, abs=5e-3)
    # the paper's pulse, open and closed loop from the same equilibrium
    events = load_pulse(1.1, 2.0, 2.5)
    runs = [simulate(plant, eq, c, events, 15.0) for c in (None, controller)]
    x_tcsc = runs[1].signal("TCSC.X")
    assert x_tcsc.max() <= 1.1 * eq.x[plant.state_names.index("TCSC.X")] * (1 + 1e-6)
    modes = [dominant_mode(run.t, run.signal("Ptie"), t_start=3.0, min_frequency_hz=0.1,
                           max_frequency_hz=2.0) for run in runs]
    assert modes[1].damping_ratio > 5 * modes[0].damping_ratio
    settle = [settling_time(run.t, run.signal("Ptie"), band=0.05, t_start=2.5,
                            final_value=eq.y[1]) for run in runs]
    assert settle[1] < 8.0 < settle[0]


@pytest.mark.slow
def test_paper_load_pulse_closed_loop_damps_faster_than_open_loop(kundur):
    registry = get_registry()
    design_plant, _ = kundur("design")
    lineariser = registry.create("lineariser", "analytic")
    scalings = {"base": (1.0, 1.0), "case-2": (1.1, 1.1), "case-3": (0.9, 0.9),
                "case-4": (1.1, 0.9), "case-5": (0.9, 1.1)}
    models = []
    for name, (l7, l9) in scalings.items():
        point = OperatingPoint(name, {"loads": {"L7": {"p": l7, "q": l7},
                                                "L9": {"p": l9, "q": l9}}})
        models.append(lineariser.linearise(design_plant, design_plant.equilibrium(point)))
    polytope = registry.create("uncertainty set", "polytope", {}, models=models)
    design = registry.create("synthesiser", "dstab-lmi").synthesise(
        polytope, Specification(min_damping_ratio=0.05), registry.create_backend("auto"))
    # the paper's design is feasible (docs/paper-replica.md): an infeasible one is a failure
    assert design.feasible, f"{design.status}: {design.message}"
    plant, eq = kundur("full", tcsc_limits=(0.9, 1.1))
    events = load_pulse(1.1, 2.0, 2.5)
    open_loop = simulate(plant, eq, None, events, 15.0)
    closed = simulate(plant, eq, design.controller, events, 15.0)
    assert closed.diagnostics["status"] == "completed"
    modes = [dominant_mode(run.t, run.signal("Ptie"), t_start=3.0, min_frequency_hz=0.1,
                           max_frequency_hz=2.0) for run in (open_loop, closed)]
    assert modes[1].damping_ratio > modes[0].damping_ratio
    settle = [settling_time(run.t, run.signal("Ptie"), band=0.05, t_start=2.5,
                            final_value=eq.y[1]) for run in (open_loop, closed)]
    assert settle[1] < settle[0]


@pytest.mark.slow
def test_tcsc_limits_hold_without_windup_in_closed_loop(kundur):
    """Tight TCSC limits (+-2 % of its steady state) that the paper's pulse drives the
    closed loop into: the reactance stays in range, leaves a limit one TCSC time constant
    after the command turns back (no wind-up), and the loop still damps the swing."""
    plant, eq = kundur("full", tcsc_limits=(0.98, 1.02))
    x0 = eq.x[plant.state_names.index("TCSC.X")]
    run = simulate(plant, eq, tie_line_rate_controller(), load_pulse(1.1, 2.0, 2.5), 10.0)
    ratio = run.signal("TCSC.X") / x0
    # the limiter switch is not located as an event, so the state may cross the limit by
    # about one step's local error (the network sees the clamped value anyway)
    assert ratio.min() >= 0.98 - 1e-4 and ratio.max() <= 1.02 + 1e-4
    assert ratio.max() > 1.02 - 1e-4 and ratio.min() < 0.98 + 1e-4  # both limits reached
    command = 1.0 + run.signal("Xsup") / x0
    for inside, beyond in ((command[:-1] < 1.02 - 0.01, ratio[1:] < 1.02 - 1e-3),
                           (command[:-1] > 0.98 + 0.01, ratio[1:] > 0.98 + 1e-3)):
        assert np.all(beyond[inside])
    mode = dominant_mode(run.t, run.signal("Ptie"), t_start=4.0, min_frequency_hz=0.1,
                         max_frequency_hz=2.0)
    assert mode.damping_ratio > 0.05


def test_integrator_jacobian_is_the_derivative_of_the_kundur_closed_loop(kundur):
    """dX'/dX that the simulator gives Radau and BDF (analytic partials, z eliminated, closed
    with the controller) equals central differences of the ODE they integrate, Newton
    included, away from the equilibrium and with the TCSC limits inside their range."""
    from tcscframe_simulation.dae import ClosedLoopDae

    plant, eq = kundur("full", tcsc_limits=(0.9, 1.1))
    bound = plant.at(eq)
    dae = ClosedLoopDae(bound, eq, tie_line_rate_controller(), algebraic_tolerance=1e-13)
    rng = np.random.default_rng(4)
    X = np.r_[eq.x * (1 + 2e-3 * rng.standard_normal(eq.x.size)), 1e-3]
    jacobian = dae.state_jacobian(0.0, X)
    numerical = np.zeros_like(jacobian)
    for i in range(X.size):
        step = np.zeros(X.size)
        step[i] = 1e-6 * max(1.0, abs(X[i]))
        numerical[:, i] = (dae.rhs(None, X + step) - dae.rhs(None, X - step)) / (2 * step[i])
    assert np.linalg.norm(jacobian - numerical) < 1e-6 * np.linalg.norm(jacobian)


@pytest.fixture(scope="module")
def pulse_reference(kundur):
    """The paper's pulse, shortened to 3 s, with the tie-line-rate controller: a tight Radau
    run (rtol 1e-9, algebraic tolerance 1e-13; it agrees with rtol 1e-10 to 3e-9 of the
    excursions on the 15 s run)."""
    plant, eq = kundur("full", tcsc_limits=(0.9, 1.1))
    events = load_pulse(1.1, 0.5, 1.0)
    return plant, eq, events, simulate(plant, eq, tie_line_rate_controller(), events, 3.0,
                                       rtol=1e-9, atol=1e-11, algebraic_tolerance=1e-13,
                                       max_step=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("method, bound", [("Radau", 2e-5), ("BDF", 5e-4)])
def test_shipped_tolerances_reach_their_accuracy_on_the_paper_pulse(pulse_reference, method,
                                                                     bound):
    """Each method at the shipped tolerances against the tight reference: the largest error
    of every state and output relative to its excursion. Measured on the 15 s run
    (bench_simulation.py --accuracy): Radau 2.5e-6, BDF 4.3e-4; here, over 3 s, Radau
    2.4e-6 and BDF 5.5e-5: the bounds leave a factor of about eight."""
    plant, eq, events, reference = pulse_reference
    run = simulate(plant, eq, tie_line_rate_controller(), events, 3.0, method=method)
    excursion = np.ptp(reference.x, axis=0)
    moving = excursion > 1e-9
    error = np.max(np.abs(run.x - reference.x), axis=0)[moving] / excursion[moving]
    assert error.max() < bound
    assert np.max(np.abs(run.y - reference.y)) < bound * np.ptp(reference.y)
