"""The engineer's specification through the LMI route (``dstab-lmi-targeted``,
tcscframe.reduction.targeted) on an analytic two-mode system whose 0.8 Hz mode the input does
not reach: the one-region design is impossible, the targeted one succeeds, the unreachable mode
is reported unchanged, and the floor certificate is re-checked here by eigenvalues of its own
LMI blocks; broken versions of the formulation fail."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.lmi.regions import certificate_check, region_certificate_margins
from tcscframe.lti.loops import closed_loop
from tcscframe.lti.polytope import VertexPolytope
from tcscframe.reduction.targeted import certify_floor, target_projection, targeted_regions
from tcscframe.schema import ModesSpec
from tcscframe.types import Specification, damping_ratio

from test_targets import mode_near, two_modes

MODES = {"targets": [{"band_hz": [0.4, 0.6], "min_damping_ratio": 0.05}],
         "others_max_loss": 0.005}


class Hull(VertexPolytope):
    name = "two-mode-hull"


def two_mode_polytope():
    """The two-mode plant and a stiffer one (mode 1 at 0.55 Hz): a two-vertex polytope."""
    plant = two_modes()
    stiffer = plant.A.copy()
    stiffer[1, 0] *= 1.2
    return Hull(models=[plant, plant.replace(A=stiffer, name="heavy")])


def design(registry, modes=MODES, **parameters):
    synthesiser = registry.create("synthesiser", "dstab-lmi-targeted",
                                  {"modes": modes, **parameters})
    return synthesiser.synthesise(two_mode_polytope(), Specification(0.0),
                                  registry.create_backend("auto"))


def test_one_region_for_every_pole_is_impossible_the_targeted_design_succeeds(registry):
    polytope = two_mode_polytope()
    backend = registry.create_backend("auto")
    plain = registry.create("synthesiser", "dstab-lmi").synthesise(
        polytope, Specification(0.05), backend)
    assert plain.controller is None          # the unreachable 3 % mode is outside 5 %

    result = design(registry)
    assert result.feasible, result.message
    controller = result.controller
    assert controller.order == 2             # designed on the target mode's two states
    floor = result.diagnostics["floor_damping_ratio"]
    # the floor: the unreachable mode's 3 % less delta (the lowest any pole may have)
    assert floor == pytest.approx(0.03 - 0.005, abs=1e-12)
    for plant in polytope.vertices():
        loop = closed_loop(plant, controller)
        poles = np.linalg.eigvals(loop.A)
        assert np.all(poles.real < 0)
        # the unreachable mode exactly unchanged (block-triangular closed loop) ...
        unreachable = mode_near(plant, 0.8)
        near = np.abs(np.abs(poles - unreachable) * np.abs(poles - np.conj(unreachable)))
        assert np.sum(near < 1e-12) == 2
        # ... and every other pole (the target's and the controller's) at 5 % or more
        assert float(damping_ratio(poles[near >= 1e-12]).min()) >= 0.05
    check = result.diagnostics["engineer_specification"]
    assert check["passed"] is True
    others = [m for m in check["modes"] if m["role"] == "other"]
    assert len(others) == 2 and all(m["closed_loop_damping_ratio"] == pytest.approx(
        0.03, abs=1e-9) for m in others)

    # the certificate, checked here: its Lyapunov matrix places every vertex's closed loop
    # (hence the hull's) in the floor cone, by eigenvalues of the LMI blocks
    assert result.diagnostics["verdict"] == "certified"
    certificate = result.certificate
    assert certificate.feasible and certificate.specification.min_damping_ratio == floor
    loops = {p.name: closed_loop(p, controller).A for p in polytope.vertices()}
    margins = region_certificate_margins(loops, certificate.lyapunov["X"], Specification(floor))
    assert certificate_check(margins).holds
    # the same matrix is no certificate of a cone above the unreachable mode's damping
    above = region_certificate_margins(loops, certificate.lyapunov["X"], Specification(0.031))
    assert not certificate_check(above).holds


def test_broken_formulations_fail(registry):
    """What the route must not do: certify the target cone for every pole (the unreachable
    mode is outside it: no Lyapunov matrix exists), or skip the full-order check (a controller
    of the wrong sign moves the target the wrong way and is refused by eigenvalues)."""
    polytope = two_mode_polytope()
    models = polytope.vertices()
    backend = registry.create_backend("auto")
    spec = ModesSpec(**MODES).build()
    result = design(registry)
    regions = targeted_regions(models, spec)
    assert regions.target.min_damping_ratio == 0.05
    target_cone = certify_floor(result.controller, models, regions.target, backend)
    assert not target_cone.feasible
    flipped = result.controller.replace(C=-result.controller.C)
    certificate = certify_floor(flipped, models, regions.floor, backend)
    loops = [closed_loop(m, flipped) for m in models]
    worst = min(float(damping_ratio(np.linalg.eigvals(l.A)).min()) for l in loops)
    assert worst < regions.floor.min_damping_ratio
    assert not certificate.feasible
    # and the synthesiser's verdict on it: no controller, the modes that miss named
    synthesiser = registry.create("synthesiser", "dstab-lmi-targeted", {"modes": MODES})
    verdict = synthesiser.judge(models, flipped, spec, Specification(0.0), backend, (), {}, 0.0)
    assert verdict.controller is None and "misses the engineer's specification" in \
        verdict.message


def test_the_design_model_holds_the_target_modes_only():
    models = two_mode_polytope().vertices()
    projection = target_projection(models, ModesSpec(**MODES).build())
    assert projection.order == 2 and [why for _lam, why in projection.kept] == ["target"]
    # the mean vertex's target mode is an eigenvalue of the reduced mean vertex exactly
    mean_A = sum(m.A for m in projection.models) / 2
    full_mean = sum(m.A for m in models) / 2
    lam = mode_near(two_modes().replace(A=full_mean), 0.5)
    assert np.min(np.abs(np.linalg.eigvals(mean_A) - lam)) < 1e-9


def test_an_unreachable_target_is_refused_with_the_reason(registry):
    result = design(registry, {"targets": [{"band_hz": [0.7, 0.9], "min_damping_ratio": 0.05}]})
    assert result.controller is None and not result.feasible
    assert "pre-flight" in result.diagnostics["reduced_design"].get("failed_stage", "") or \
        "move" in result.message


def test_a_design_order_is_refused_with_the_reason(registry):
    from tcscframe.errors import ConfigurationError, PluginError

    with pytest.raises((ConfigurationError, PluginError, ValueError), match="design_order"):
        registry.create("synthesiser", "dstab-lmi-targeted",
                        {"modes": MODES, "design_order": 2})


def test_a_run_designs_for_the_engineer_specification(tmp_path, write_yaml):
    """Through the whole run: the targeted synthesiser's controller, the floor certificate in
    the record, the engineer's specification met per mode class, the unreachable mode at 3 %."""
    import json

    from tcscframe.cli import main
    from tcscframe.modelio import write_model

    files = [write_model(m, tmp_path / f"{m.name}.npz").name
             for m in two_mode_polytope().vertices()]
    path = write_yaml(f"""
        name: targeted-design
        uncertainty: {{name: statespace, parameters: {{files: {files}}}}}
        synthesis:
          name: dstab-lmi-targeted
          parameters:
            modes:
              targets: [{{band_hz: [0.4, 0.6], min_damping_ratio: 0.05}}]
              others_max_loss: 0.005
          specification: {{min_damping_ratio: 0.025}}
        validation:
          specification: {{min_damping_ratio: 0.025}}
          interior_samples: 5
          modes:
            targets: [{{band_hz: [0.4, 0.6], min_damping_ratio: 0.05}}]
            others_max_loss: 0.005
        outputs: {{figures: false}}
        """)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    record = json.loads((tmp_path / "out" / "result.json").read_text())
    entry = record["verification"]["controllers"]["full"]
    assert entry["meets_specification"] is True
    check = entry["engineer_specification"]
    assert check["passed"] is True
    assert check["by_role"]["target"]["min_damping_ratio"] >= 0.05
    assert check["by_role"]["other"]["min_damping_ratio"] == pytest.approx(0.03, abs=1e-9)


def crossed_two_modes(scale=1.0):
    """Mode 1 (0.5 Hz, 2 %) driven by u1 and seen in y2; mode 2 (0.8 Hz, 3 %) driven by u2
    and seen in y1: each mode needs a cross channel, no decentralised (y1 -> u1, y2 -> u2)
    controller moves either."""
    from test_targets import oscillator_block

    from tcscframe.types import LinearModel

    A = np.zeros((4, 4))
    A[:2, :2], A[2:, 2:] = oscillator_block(0.5, 0.02), oscillator_block(0.8, 0.03)
    A[1, 0] *= scale
    B = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    C = np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 0.0]])
    return LinearModel(A, B, C, input_names=("u1", "u2"), output_names=("y1", "y2"),
                       name=f"crossed-{scale:g}")


def test_dstab_lmi_designs_a_wide_area_mimo_controller(registry):
    """Two inputs, two outputs, a two-vertex polytope: a 2 x 2 controller, certified, every
    closed-loop pole at 5 % by numpy; no single channel of it would do."""
    polytope = Hull(models=[crossed_two_modes(1.0), crossed_two_modes(1.2)])
    backend = registry.create_backend("auto")
    result = registry.create("synthesiser", "dstab-lmi").synthesise(
        polytope, Specification(0.05), backend)
    assert result.feasible, result.message
    K = result.controller
    assert K.input_names == ("y1", "y2") and K.output_names == ("u1", "u2")
    assert result.certificate.feasible
    for plant in polytope.vertices():
        poles = np.linalg.eigvals(closed_loop(plant, K).A)
        assert float(damping_ratio(poles).min()) >= 0.05
    # no one channel of it (y_j -> u_i alone) meets the specification: the two modes need
    # both cross channels, each moves one mode and leaves the other where it was
    from tcscframe.types import LinearModel

    plant = polytope.vertices()[0]
    for i in range(2):
        for j in range(2):
            C = np.zeros_like(K.C)
            C[i] = K.C[i]
            B = np.zeros_like(K.B)
            B[:, j] = K.B[:, j]
            channel = LinearModel(K.A, B, C, input_names=K.input_names,
                                  output_names=K.output_names, name=f"K{i}{j}")
            poles = np.linalg.eigvals(closed_loop(plant, channel).A)
            assert float(damping_ratio(poles).min()) < 0.05
            unchanged = [f for f in (0.5, 0.8)
                         if np.min(np.abs(poles - mode_near(plant, f))) < 1e-9]
            assert unchanged, (i, j)


def coupled_two_devices(scale=1.0):
    """Mode 1 (0.5 Hz, 2 %) driven by u1 and seen in y1, mode 2 (0.8 Hz, 2 %) by u2 and y2,
    the two coupled (mode 2's velocity drives mode 1, and the other way round, weakly)."""
    from test_targets import oscillator_block

    from tcscframe.types import LinearModel

    A = np.zeros((4, 4))
    A[:2, :2], A[2:, 2:] = oscillator_block(0.5, 0.02), oscillator_block(0.8, 0.02)
    A[1, 0] *= scale
    A[1, 3], A[3, 1] = 0.3, 0.2
    B = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    C = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    return LinearModel(A, B, C, input_names=("u1", "u2"), output_names=("y1", "y2"),
                       name=f"coupled-{scale:g}")


def test_a_decentralised_design_keeps_its_block_structure_and_meets_the_specification(
        registry):
    """dstab-lmi-sequential: device 1 (y1 -> u1) for the 0.5 Hz mode, then device 2 (y2 -> u2)
    for the 0.8 Hz mode on the loop closed with device 1; the block-diagonal controller's
    cross blocks are exactly zero, both modes at 5 % by numpy at both vertices, the floor
    certificate re-checked here."""
    polytope = Hull(models=[coupled_two_devices(1.0), coupled_two_devices(1.1)])
    band = lambda lo, hi: {"targets": [{"band_hz": [lo, hi], "min_damping_ratio": 0.05}]}
    result = registry.create("synthesiser", "dstab-lmi-sequential", {
        "modes": band(0.4, 0.9),
        "devices": [{"inputs": ["u1"], "outputs": ["y1"], "modes": band(0.4, 0.6)},
                    {"inputs": ["u2"], "outputs": ["y2"], "modes": band(0.7, 0.9)}],
    }).synthesise(polytope, Specification(0.0), registry.create_backend("auto"))
    assert result.feasible, result.message
    K = result.controller
    assert K.input_names == ("y1", "y2") and K.output_names == ("u1", "u2")
    n1 = result.diagnostics["devices"][0]["design_order"]
    assert n1 == 2 and K.order == 4
    # the block structure: device 1's states read only y1 and drive only u1, device 2's y2/u2
    assert np.all(K.A[:n1, n1:] == 0) and np.all(K.A[n1:, :n1] == 0)
    assert np.all(K.B[:n1, 1] == 0) and np.all(K.B[n1:, 0] == 0)
    assert np.all(K.C[0, n1:] == 0) and np.all(K.C[1, :n1] == 0)
    loops = {}
    for plant in polytope.vertices():
        loop = closed_loop(plant, K)
        loops[plant.name] = loop.A
        poles = np.linalg.eigvals(loop.A)
        assert float(damping_ratio(poles).min()) >= 0.05, plant.name
    certificate = result.certificate
    floor = result.diagnostics["floor_damping_ratio"]
    assert result.diagnostics["verdict"] == "certified" and floor == pytest.approx(0.05)
    margins = region_certificate_margins(loops, certificate.lyapunov["X"], Specification(floor))
    assert certificate_check(margins).holds
    assert result.diagnostics["engineer_specification"]["passed"] is True


def test_devices_sharing_a_signal_are_refused(registry):
    from tcscframe.errors import ConfigurationError, PluginError

    modes = {"targets": [{"band_hz": [0.4, 0.6], "min_damping_ratio": 0.05}]}
    with pytest.raises((ConfigurationError, PluginError, ValueError), match="share outputs"):
        registry.create("synthesiser", "dstab-lmi-sequential", {
            "modes": modes, "devices": [{"inputs": ["u1"], "outputs": ["y1"], "modes": modes},
                                        {"inputs": ["u2"], "outputs": ["y1"], "modes": modes}]})


def test_a_device_that_cannot_reach_its_target_gives_no_controller(registry):
    """A device (y2 -> u2) asked for the 0.5 Hz mode, which it does not reach once the
    coupling is gone: no controller, and the message names the device."""
    models = []
    for scale in (1.0, 1.1):
        m = coupled_two_devices(scale)
        A = m.A.copy()
        A[1, 3] = A[3, 1] = 0.0                       # no coupling: u2 cannot reach mode 1
        models.append(m.replace(A=A))
    band = {"targets": [{"band_hz": [0.4, 0.6], "min_damping_ratio": 0.05}]}
    result = registry.create("synthesiser", "dstab-lmi-sequential", {
        "modes": band, "devices": [{"inputs": ["u2"], "outputs": ["y2"], "modes": band}],
    }).synthesise(Hull(models=models), Specification(0.0), registry.create_backend("auto"))
    assert result.controller is None and not result.feasible
    assert result.message.startswith("device 1 (y2 -> u2)")


def test_keep_dominant_adds_the_actuator_pole_never_a_mode_below_the_design_damping():
    """The two-mode plant behind a 0.1 s actuator lag: with keep_dominant 2 the design model
    holds the target mode and the lag's pole (damping 1); the unreachable 0.8 Hz mode at 3 %
    is below the design damping and never joins, however many are asked for."""
    from tcscframe.types import LinearModel

    base = two_modes()
    A = np.zeros((5, 5))
    A[:4, :4] = base.A
    A[:4, 4:] = base.B                                # the lag's output drives the plant
    A[4, 4] = -10.0
    B = np.zeros((5, 1))
    B[4, 0] = 10.0
    C = np.hstack([base.C, [[0.0]]])
    plant = LinearModel(A, B, C, input_names=("u",), output_names=("y",), name="with-lag")
    projection = target_projection([plant], ModesSpec(**MODES).build(), keep_dominant=2,
                                   design_damping=0.1)
    assert [why for _lam, why in projection.kept] == ["target", "dominant"]
    assert projection.kept[1][0] == pytest.approx(-10.0)
    assert projection.order == 3


def test_the_targeted_route_designs_a_mimo_controller(registry):
    """dstab-lmi-targeted on the crossed 2 x 2 plant, one mode targeted (0.5 Hz at 5 %), the
    other (0.8 Hz at 3 %) to be kept within half a point: a 2 x 2 controller on the target's
    two states, the specification met by numpy at both vertices."""
    polytope = Hull(models=[crossed_two_modes(1.0), crossed_two_modes(1.2)])
    result = registry.create("synthesiser", "dstab-lmi-targeted", {"modes": MODES}).synthesise(
        polytope, Specification(0.0), registry.create_backend("auto"))
    assert result.feasible, result.message
    K = result.controller
    assert K.order == 2 and K.input_names == ("y1", "y2") and K.output_names == ("u1", "u2")
    for plant in polytope.vertices():
        loop = closed_loop(plant, K)
        poles = np.linalg.eigvals(loop.A)
        assert np.all(poles.real < 0)
        other = mode_near(loop, 0.8)
        assert float(damping_ratio([other])[0]) >= 0.03 - 0.005
        target = [p for p in poles if abs(p - other) > 1e-9 and abs(p - np.conj(other)) > 1e-9]
        assert float(damping_ratio(np.array(target)).min()) >= 0.05
