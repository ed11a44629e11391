"""The pipeline end to end on linear models from files (fast: 8 states, 3 vertices)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tcscframe.cli import main
from tcscframe.modelio import read_models, write_model
from tcscframe.testing.synthetic import synthetic_polytope
from tcscframe.types import damping_ratio

from support.independent import (closed_loop_matrix, frequency_response,
                                 hankel_singular_values, loop_min_damping)
from support.results import read_result


@pytest.fixture
def design_case(tmp_path, write_yaml, registry):
    if "dstab-lmi" not in registry.names("synthesiser"):
        pytest.skip("dstab-lmi not registered")
    files = []
    for model in synthetic_polytope(n_states=8, n_vertices=3, spread=0.02, seed=2):
        files.append(write_model(model, tmp_path / f"{model.name}.mat").name)
    return write_yaml(f"""
        name: synthetic-design
        uncertainty:
          name: statespace
          parameters: {{files: {files}}}
        synthesis:
          name: dstab-lmi
          specification: {{min_damping_ratio: 0.05}}
        reduction:
          name: balanced-truncation
          order: 4
          compare: [residualisation]
        validation:
          interior_samples: 50
          seed: 1
        """)


def test_design_reduce_verify_report(design_case, tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(design_case), "--out", str(out)]) == 0
    result = read_result(out)
    design = result["design"]
    assert design["status"] == "feasible" and design["order"] == 8
    assert design["certificate"]["feasible"] and design["certificate"]["worst_margin"] < 0
    full = result["verification"]["controllers"]["full"]
    assert full["certified"] is True and full["meets_specification"] is True
    assert full["points_checked"] == {"vertex": 3, "interior": 50}
    # the saved controller closes the loop with every vertex inside the sector
    [controller] = read_models(out / "controller-full.npz")
    from tcscframe.lti.loops import closed_loop

    vertices = [read_models(path)[0] for path in sorted(tmp_path.glob("vertex-*.mat"))]
    assert len(vertices) == 3
    for vertex in vertices:
        assert damping_ratio(closed_loop(vertex, controller).poles()).min() >= 0.05
    reduced = result["verification"]["controllers"]["reduced"]
    # the saved reduced controller is the full one within the balanced-truncation bound
    # 2 * (sum of the discarded Hankel singular values, computed here from scipy's gramians),
    # with the same sign: its frequency response, not only its poles, is checked
    [saved_reduced] = read_models(out / "controller-reduced.npz")
    assert saved_reduced.order == 4
    hsv_here = hankel_singular_values(controller)
    bound = 2 * hsv_here[4:].sum()
    omega = np.logspace(-2, 3, 400)
    error = np.abs(frequency_response(controller, omega)
                   - frequency_response(saved_reduced, omega)).max()
    assert error <= bound * (1 + 1e-6)
    assert np.allclose(result["reduction"]["hankel_singular_values"], hsv_here, rtol=1e-6)
    # its damping on the vertices, from closed loops built here by the textbook formula, is
    # the reported one; this polytope keeps both controllers far above 5 % (14.5 % and 13.6 %)
    here = loop_min_damping(vertices, saved_reduced)
    assert reduced["min_damping_ratio_by_kind"]["vertex"] == pytest.approx(here, rel=1e-9)
    assert here > 0.10 and loop_min_damping(vertices, controller) > 0.10
    assert full["min_damping_ratio_by_kind"]["vertex"] == pytest.approx(
        loop_min_damping(vertices, controller), rel=1e-9)
    assert reduced["certified"] is True and reduced["meets_specification_everywhere"] is True
    assert reduced["message"].startswith("reduced controller meets the specification")
    assert f"minimum damping {100 * here:.2f}%" in reduced["message"]
    assert result["reduction"]["order"] == 4
    assert "order_selection" not in result        # the order was given, not selected
    hsv = result["reduction"]["hankel_singular_values"]
    assert np.all(np.diff(hsv) <= 1e-12)
    assert result["reduction"]["hinf_error"] <= result["reduction"]["error_bound"] * (1 + 1e-6)
    assert {"controller-full.npz", "controller-full.mat", "controller-reduced.npz",
            "bode-full-vs-reduced.png", "report.md", "report.html"} <= set(result["files"])
    report = (out / "report.md").read_text()
    assert "Verification" in report and "F(s) =" in report
    assert controller.order == 8
    _check_deployment_files(out, result, controller)


def _check_deployment_files(out, result, controller):
    """The deployment files reproduce the state-space controller: the exact chain to 1e-9,
    the PST / IEEEST / PSS2A / PSS2B parameter sets to their reported error, the discrete version to its
    reported error below 0.2 x Nyquist."""
    from tcscframe.lti.discrete import comparison_frequencies
    from tcscframe.lti.leadlag import band_frequencies, siso_response
    from tcscframe.lti.pss_formats import ieeest_response, pss2_response, pst_response

    assert {"controller-full-leadlag.json", "controller-full-pss_con.txt",
            "controller-full-discrete.npz"} <= set(result["files"])
    entry = result["deployment"]["full"]
    assert entry["checks"]["order"] == controller.order
    export = json.loads((out / "controller-full-leadlag.json").read_text())
    f = band_frequencies()
    reference = siso_response(controller, f)
    scale = np.max(np.abs(reference))
    chain = export["chain"]
    s = 2j * np.pi * f
    value = chain["gain"] * np.ones_like(s)
    for tw in chain["washouts_s"]:
        value *= s * tw / (1 + s * tw)
    for stage in chain["stages_s"]:
        value *= (1 + s * stage["T_lead"]) / (1 + s * stage["T_lag"])
    for section in chain["sections"]:
        (b1, b2), (a1, a2) = section["numerator_b1_b2"], section["denominator_a1_a2"]
        value *= (1 + b1 * s + b2 * s ** 2) / (1 + a1 * s + a2 * s ** 2)
    assert np.max(np.abs(value - reference)) <= 1e-9 * scale
    for key, response in (("pst", pst_response), ("ieeest", ieeest_response),
                          ("pss2a", pss2_response), ("pss2b", pss2_response)):
        form = export[key]
        error = np.max(np.abs(response(form["parameters"], f) - reference)) / scale
        assert error <= form["max_relative_error"] * (1 + 1e-9) + 1e-12, key
    row = [line for line in (out / "controller-full-pss_con.txt").read_text().splitlines()
           if not line.startswith("%")]
    if export["pst"].get("accepted", True):
        assert len(row) == 1 and float(row[0].split()[2]) == export["pst"]["parameters"]["K"]
    else:
        assert row == [] and export["pst"]["max_relative_error"] > 0.1
    discrete = np.load(out / "controller-full-discrete.npz")
    fd = comparison_frequencies(1 / float(discrete["dt"]))
    z = np.exp(2j * np.pi * fd * float(discrete["dt"]))
    from tcscframe.lti.norms import transfer_function_at

    sampled = transfer_function_at((discrete["A"], discrete["B"], discrete["C"], discrete["D"]),
                                   z)[:, 0, 0]
    continuous = siso_response(controller, fd)
    error = np.max(np.abs(sampled - continuous)) / np.max(np.abs(continuous))
    assert error == pytest.approx(float(discrete["max_relative_error"]), rel=1e-9)
    # Tustin prewarped at fp: the discrete response at f is the continuous one at
    # tan(pi f dt) / tan(pi fp dt) fp, exactly
    dt, fp = float(discrete["dt"]), float(discrete["prewarp_hz"])
    warped = np.tan(np.pi * fd * dt) / np.tan(np.pi * fp * dt) * fp
    np.testing.assert_allclose(sampled, siso_response(controller, warped), rtol=1e-7,
                               atol=1e-9 * np.max(np.abs(continuous)))


def test_infeasible_design_exits_3_and_records_why(tmp_path, write_yaml, registry):
    if "dstab-lmi" not in registry.names("synthesiser"):
        pytest.skip("dstab-lmi not registered")
    files = [write_model(m, tmp_path / f"{m.name}.npz").name
             for m in synthetic_polytope(n_states=4, n_vertices=2, seed=2)]
    path = write_yaml(f"""
        name: impossible
        uncertainty: {{name: statespace, parameters: {{files: {files}}}}}
        synthesis:
          name: dstab-lmi
          specification: {{min_damping_ratio: 0.9, max_pole_magnitude: 0.5}}
        validation: {{interior_samples: 5}}
        """)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 3
    result = read_result(out)
    assert result["status"] == "infeasible"
    assert result["design"]["order"] is None
    assert "infeasible" in result["design"]["message"].lower()
    assert not any(name.startswith("controller") for name in result["files"])


def test_vertex_dependent_verification_when_the_quadratic_test_fails(tmp_path, write_yaml,
                                                                     registry):
    """A given controller that only the vertex-dependent test certifies (the seeded family of
    tests/core/test_robust_lmi.py): the pipeline falls back to it and says which test certified."""
    from support.robust import hull_min_damping as _hull_min_damping
    from support.robust import two_vertex_family as _two_vertex_family
    from tcscframe.analysis.certificates import certified_damping, closed_loop_matrices
    from tcscframe.types import LinearModel

    backend = registry.create_backend("auto")
    B, C = np.array([[1.0], [0.0], [0.0]]), np.array([[0.0, 1.0, 0.0]])
    plants = [LinearModel(A, B, C, name=name) for name, A in _two_vertex_family(seed=1).items()]
    controller = LinearModel([[-5.0]], [[0.2]], [[0.3]], input_names=("y0",),
                             output_names=("u0",), name="K")
    closed = closed_loop_matrices(controller, plants)
    quadratic = certified_damping(closed, backend, "quadratic", tol=5e-3)
    zeta = 0.5 * (quadratic.bracket[1] + _hull_min_damping(closed, count=3000))
    files = [write_model(p, tmp_path / f"plant{k}.npz").name for k, p in enumerate(plants)]
    write_model(controller, tmp_path / "K.npz")

    def run(condition):
        path = write_yaml(f"""
            name: given-controller
            uncertainty: {{name: statespace, parameters: {{files: {files}}}}}
            controller: {{file: K.npz}}
            validation:
              specification: {{min_damping_ratio: {zeta:.6f}}}
              lmi_condition: {condition}
              interior_samples: 100
            """, name=f"{condition}.yaml")
        out = tmp_path / condition
        assert main(["run", str(path), "--out", str(out)]) == 0
        return read_result(out)["verification"]["controllers"]

    quadratic_only = run("quadratic")["full"]
    assert quadratic_only["certified"] is False
    assert quadratic_only["all_points_in_region"] is True
    fallback = run("vertex-dependent-if-needed")["full"]
    assert fallback["certified"] is True
    assert fallback["certificate_condition"] == "vertex-dependent"
    assert fallback["meets_specification"] is True


def _without_timings(value):
    if isinstance(value, dict):
        return {k: _without_timings(v) for k, v in value.items()
                if k not in ("timings_s", "wall_time_s", "solve_time_s", "setup_time_s",
                             "construction_time_s", "time_s", "software", "platform")}
    if isinstance(value, list):
        return [_without_timings(v) for v in value]
    return value


def test_the_deadline_during_the_full_controllers_early_tasks_stops_the_run(
        design_case, tmp_path, monkeypatch):
    """The designed controller's tasks are set up right after the design, their errors left
    for the verify stage, which sets them up again; the run's deadline (raised there by its
    alarm) is not one of them: it stops the run at once, though the second setup would pass."""
    import tcscframe.run.verify as verify
    from tcscframe.deadline import TimeLimitError
    from tcscframe.pipeline import Progress, run_experiment

    calls = []
    original = verify.validation_models

    def first_call_times_out(context):
        calls.append(context)
        if len(calls) == 1:
            raise TimeLimitError("the alarm, while the early tasks were set up")
        return original(context)

    monkeypatch.setattr(verify, "validation_models", first_call_times_out)
    with pytest.raises(TimeLimitError):
        run_experiment(design_case, tmp_path / "out", progress=Progress(None), workers=2)
    assert len(calls) == 1 and not (tmp_path / "out").exists()


def test_concurrent_and_serial_runs_record_the_same(design_case, tmp_path):
    from tcscframe.pipeline import Progress, run_experiment

    serial = run_experiment(design_case, tmp_path / "serial", progress=Progress(None),
                            workers=1)
    concurrent = run_experiment(design_case, tmp_path / "concurrent", progress=Progress(None),
                                workers=2)
    assert set(serial.verification.controllers) == {"full", "reduced",
                                                    "reduced:residualisation"}
    written = [read_result(tmp_path / name)
               for name in ("serial", "concurrent")]
    assert _without_timings(written[0]) == _without_timings(written[1])
    assert concurrent.timings_s["verify+simulate (wall)"] > 0
    # the figures drawn in the run's pool (as PNG bytes) are the ones drawn at the end
    figures = sorted(serial.figures.values())
    assert figures and figures == sorted(concurrent.figures.values())
    for name in figures:
        assert (tmp_path / "serial" / name).read_bytes() == \
            (tmp_path / "concurrent" / name).read_bytes(), name


def test_the_design_certificate_is_reused_and_agrees_with_the_lmi(design_case, tmp_path):
    """The full controller is certified by the design's closed-loop Lyapunov matrix, checked
    by eigenvalues on the verification's own closed loops; the verification LMI, solved
    independently, certifies the same controller, and a matrix that is no certificate is
    refused (the LMI then decides)."""
    from tcscframe.analysis.verification import verify
    from tcscframe.pipeline import Progress, run_experiment
    from tcscframe.run.state import UncertaintyOutcome
    from tcscframe.run.verify import design_lyapunov_certificate
    from tcscframe.types import CLOSED_LOOP_LYAPUNOV, Specification
    from tcscframe.api import uncertainty_set

    result = run_experiment(design_case, tmp_path / "out", progress=Progress(None))
    full = result.verification.controllers["full"]
    assert full.certified and "design's closed-loop Lyapunov matrix" in \
        full.certificate_message and full.certificate_margin < 0
    assert full.certificate_condition == "quadratic-d-stability"
    [controller] = read_models(tmp_path / "out" / "controller-full.npz")
    vertices = [read_models(path)[0] for path in sorted(tmp_path.glob("vertex-*.mat"))]
    polytope = uncertainty_set(vertices)
    spec = Specification(0.05)
    independent = verify(controller, polytope, spec, "auto", interior_samples=0)
    assert independent.certificate.feasible
    outcome = UncertaintyOutcome(polytope, tuple(vertices))
    offered = independent.certificate.__class__(
        True, "test", spec, {}, {}, {CLOSED_LOOP_LYAPUNOV: np.eye(2 * controller.order)})
    # P = I is no Lyapunov matrix of these loops: A + A^T has a positive eigenvalue on some
    # vertex (numpy), and the sector block's diagonal is sin(theta) (A P + P A^T), so it is
    # refused; the design's own P was accepted above (the certificate message)
    loops = [closed_loop_matrix(v, controller) for v in vertices]
    assert max(np.linalg.eigvalsh(A + A.T).max() for A in loops) > 0
    assert design_lyapunov_certificate(controller, outcome, spec, offered) is None
    # the verification's X (form M X) gives P = X^-1 (form P M, the design's) by congruence:
    # offered as the design's, it is accepted, re-checked here by numpy's sector block
    P = np.linalg.inv(independent.certificate.lyapunov["X"])
    theta = np.arccos(0.05)
    for A in loops:
        N = P @ A
        block = np.block([[np.sin(theta) * (N + N.T), np.cos(theta) * (N - N.T)],
                          [-np.cos(theta) * (N - N.T), np.sin(theta) * (N + N.T)]])
        assert np.linalg.eigvalsh(0.5 * (block + block.T)).max() < 0
    design_P = offered.__class__(True, "test", spec, {}, {}, {CLOSED_LOOP_LYAPUNOV: P})
    reused = design_lyapunov_certificate(controller, outcome, spec, design_P)
    assert reused is not None and reused.feasible
    assert reused.condition == "quadratic-d-stability" and reused.specification is spec
    assert np.array_equal(reused.lyapunov["P"], P)
    assert reused.condition_numbers["P"] == pytest.approx(np.linalg.cond(P), rel=1e-6)
    assert set(reused.margins) and max(reused.margins.values()) < 0
    refused = offered.__class__(False, "test", spec, {}, {}, {CLOSED_LOOP_LYAPUNOV: P})
    assert design_lyapunov_certificate(controller, outcome, spec, refused) is None
    assert design_lyapunov_certificate(controller, outcome, Specification(0.99), offered) is None




def _polytope_files(tmp_path):
    files = []
    for model in synthetic_polytope(n_states=8, n_vertices=3, spread=0.02, seed=2):
        files.append(write_model(model, tmp_path / f"{model.name}.mat").name)
    return files


def test_error_bound_selection_picks_the_smallest_order_within_the_tolerance(tmp_path,
                                                                             write_yaml):
    """``selection: {criterion: error-bound}``: the order is the smallest whose a-priori bound
    2 * (sum of the discarded Hankel singular values, from scipy's gramians here) is within
    the tolerance; the reducer's parameters reach it (the record names the square-root
    variant); the reduced controller is within that bound of the full one."""
    path = write_yaml(f"""
        name: selection
        uncertainty: {{name: statespace, parameters: {{files: {_polytope_files(tmp_path)}}}}}
        synthesis: {{name: dstab-lmi, specification: {{min_damping_ratio: 0.05}}}}
        reduction:
          name: balanced-truncation
          parameters: {{variant: square-root}}
          selection: {{orders: [2, 3, 4, 5, 6, 7], criterion: error-bound, tolerance: 1.0}}
        validation: {{interior_samples: 0, lmi: false}}
        """)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 0
    result = read_result(out)
    [full] = read_models(out / "controller-full.npz")
    hsv = hankel_singular_values(full)
    expected = min(k for k in range(2, 8) if 2 * hsv[k:].sum() <= 1.0)
    assert 2 * hsv[expected - 1:].sum() > 1.0       # the order below it is not enough
    assert result["reduction"]["order"] == expected
    selection = result["order_selection"]          # the trace of the orders tried
    assert selection["selected_order"] == expected
    assert [c["order"] for c in selection["candidates"]] == list(range(2, expected + 1))
    assert [c["passed"] for c in selection["candidates"]] == [False] * (expected - 2) + [True]
    report = (out / "report.md").read_text()  # one row per order tried, in the report too
    for c in selection["candidates"]:
        assert f"| {c['order']} | {'yes' if c['passed'] else 'NO'} | " in report
    assert "square-root" in result["reduction"]["notes"]
    [reduced] = read_models(out / "controller-reduced.npz")
    omega = np.logspace(-2, 3, 400)
    assert np.abs(frequency_response(full, omega) - frequency_response(reduced, omega)).max() \
        <= 2 * hsv[expected:].sum() * (1 + 1e-6)


def test_closed_loop_weighted_reduction_gets_the_vertices(tmp_path, write_yaml):
    """The closed-loop-weighted reducer needs the plant models (it raises without them): the
    reduce stage hands it the uncertainty set's vertices, and its order-4 controller keeps
    the vertices' closed loops stable (numpy's eigenvalues of the textbook loops)."""
    path = write_yaml(f"""
        name: weighted
        uncertainty: {{name: statespace, parameters: {{files: {_polytope_files(tmp_path)}}}}}
        synthesis: {{name: dstab-lmi, specification: {{min_damping_ratio: 0.05}}}}
        reduction: {{name: closed-loop-weighted, order: 4}}
        validation: {{interior_samples: 0, lmi: false}}
        """)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 0
    result = read_result(out)
    assert result["reduction"]["method"] == "closed-loop-weighted"
    assert result["reduction"]["order"] == 4
    [reduced] = read_models(out / "controller-reduced.npz")
    vertices = [read_models(p)[0] for p in sorted(tmp_path.glob("vertex-*.mat"))]
    assert loop_min_damping(vertices, reduced) == pytest.approx(
        result["verification"]["controllers"]["reduced"]["min_damping_ratio"], rel=1e-9)
    assert loop_min_damping(vertices, reduced) > 0


def test_verification_selection_picks_an_order_that_meets_the_specification(tmp_path,
                                                                          write_yaml):
    """``selection: {criterion: verification}``: each candidate is verified (vertices, LMI);
    the chosen order's controller keeps 5 % on every vertex by numpy's eigenvalues of the
    textbook loops, and is certified."""
    path = write_yaml(f"""
        name: selection-by-verification
        uncertainty: {{name: statespace, parameters: {{files: {_polytope_files(tmp_path)}}}}}
        synthesis: {{name: dstab-lmi, specification: {{min_damping_ratio: 0.05}}}}
        reduction:
          name: balanced-truncation
          selection: {{orders: [2, 3, 4], criterion: verification}}
        validation: {{interior_samples: 0}}
        """)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 0
    result = read_result(out)
    assert result["reduction"]["order"] in (2, 3, 4) and result["order_selection"]
    [reduced] = read_models(out / "controller-reduced.npz")
    vertices = [read_models(p)[0] for p in sorted(tmp_path.glob("vertex-*.mat"))]
    assert reduced.order == result["reduction"]["order"]
    assert loop_min_damping(vertices, reduced) >= 0.05
    assert result["verification"]["controllers"]["reduced"]["certified"] is True
