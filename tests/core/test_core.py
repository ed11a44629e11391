"""Core types, interconnection, polytope arithmetic, model files and atomic results."""

from __future__ import annotations


import control
import numpy as np
import pytest

from tcscframe.lti.loops import closed_loop
from tcscframe.modelio import read_models, write_model
from tcscframe.lti.polytope import VertexPolytope, convex_combination
from tcscframe.results import to_jsonable
from tcscframe.testing.synthetic import synthetic_polytope
from tcscframe.types import LinearModel, Specification, damping_ratio


class Hull(VertexPolytope):
    name = "hull"


def test_linear_model_is_immutable_and_checked():
    model = LinearModel([[-1.0, 2.0], [0.0, -3.0]], [[1.0], [0.0]], [[1.0, 0.0]])
    with pytest.raises(ValueError):
        model.A[0, 0] = 5.0
    with pytest.raises(ValueError, match="non-finite"):
        LinearModel([[np.nan]], [[1.0]], [[1.0]])
    with pytest.raises(ValueError, match="names"):
        LinearModel([[-1.0]], [[1.0]], [[1.0]], state_names=("a", "b"))
    assert model.D.shape == (1, 1) and model.state_names == ("x0", "x1")


def test_statespace_round_trip_keeps_names():
    model = LinearModel([[-1.0]], [[2.0]], [[3.0]], [[0.5]], state_names=("w",),
                        input_names=("Xsup",), output_names=("Ptie",), name="base")
    back = LinearModel.from_statespace(model.to_statespace())
    assert back.same_signals(model) and back.name == "base"
    np.testing.assert_array_equal(back.D, model.D)


def test_damping_ratio_and_region():
    s = np.array([-1 + 10j, -1 - 10j, -2.0, 0.5])
    zeta = damping_ratio(s)
    np.testing.assert_allclose(zeta[:3], [1 / np.sqrt(101), 1 / np.sqrt(101), 1.0])
    assert zeta[3] == -1.0
    spec = Specification(0.05, min_decay_rate=0.5, max_pole_magnitude=20)
    assert spec.contains([-1 + 10j, -1 - 10j])
    assert not spec.contains([-0.4 + 1j])          # decay 0.4 < 0.5
    assert not spec.contains([-0.1 + 10j])         # zeta ~ 1 %
    assert not spec.contains([-25.0])              # outside the disk
    with pytest.raises(ValueError):
        Specification(1.0)


def test_closed_loop_matches_python_control_feedback():
    rng = np.random.default_rng(4)
    plant = LinearModel(rng.standard_normal((4, 4)) - 3 * np.eye(4), rng.standard_normal((4, 1)),
                        rng.standard_normal((1, 4)), [[0.3]], input_names=("u",),
                        output_names=("y",))
    controller = LinearModel(-np.eye(2), rng.standard_normal((2, 1)), rng.standard_normal((1, 2)),
                             [[0.2]], input_names=("y",), output_names=("u",))
    ours = closed_loop(plant, controller)
    # python-control: feedback(G, K, sign=+1) is the loop with u = w + K y
    reference = control.feedback(plant.to_statespace(), controller.to_statespace(), sign=1)
    np.testing.assert_allclose(np.sort_complex(ours.poles()),
                               np.sort_complex(reference.poles()), rtol=1e-9, atol=1e-12)
    w = np.array([0.0, 0.3, 1.7, 9.0])
    np.testing.assert_allclose(ours.to_statespace()(1j * w), reference(1j * w), rtol=1e-9)


def test_closed_loop_rejects_unknown_signal():
    plant = LinearModel([[-1.0]], [[1.0]], [[1.0]], input_names=("u",), output_names=("y",))
    controller = LinearModel([[-1.0]], [[1.0]], [[1.0]], input_names=("z",),
                             output_names=("u",))
    with pytest.raises(ValueError, match="controller inputs"):
        closed_loop(plant, controller)


def test_polytope_membership_by_weights():
    vertices = synthetic_polytope(n_states=4, n_vertices=3, seed=2)
    hull = Hull(models=vertices)
    weights = np.array([0.2, 0.5, 0.3])
    inside = convex_combination(vertices, weights, "inside")
    np.testing.assert_allclose(hull.weights_of(inside), weights, atol=1e-7)
    # the affine (not convex) combination with a negative weight is outside
    outside = convex_combination(vertices, [1.0, 0.0, 0.0], "x").replace(
        A=1.6 * vertices[0].A - 0.6 * vertices[1].A)
    assert not hull.contains(outside)
    for sample in hull.sample(20, seed=5):
        w = np.asarray(sample.metadata["weights"])
        assert np.all(w >= 0) and abs(w.sum() - 1) < 1e-12
        assert hull.contains(sample)


@pytest.mark.parametrize("suffix", [".npz", ".mat"])
def test_model_files_round_trip(tmp_path, suffix):
    model = LinearModel(np.diag([-1.0, -2.0]), [[1.0], [1.0]], [[1.0, 0.0]],
                        state_names=("delta", "omega"), input_names=("Xsup",),
                        output_names=("Ptie",), name="m")
    path = write_model(model, tmp_path / f"m{suffix}")
    [back] = read_models(path)
    assert back.same_signals(model)
    np.testing.assert_array_equal(back.A, model.A)


def test_stacked_model_file(tmp_path):
    A = np.stack([-np.eye(2), -2 * np.eye(2)])
    np.savez(tmp_path / "family.npz", A=A, B=np.ones((2, 2, 1)), C=np.ones((2, 1, 2)),
             names=np.array(["light", "heavy"]))
    models = read_models(tmp_path / "family.npz")
    assert [m.name for m in models] == ["light", "heavy"]


def test_model_file_errors(tmp_path):
    from tcscframe.errors import ConfigurationError

    np.savez(tmp_path / "bad.npz", A=np.eye(2))
    with pytest.raises(ConfigurationError, match="missing arrays"):
        read_models(tmp_path / "bad.npz")
    with pytest.raises(ConfigurationError, match="cannot read"):
        read_models(tmp_path / "absent.npz")
    (tmp_path / "m.txt").write_text("")
    with pytest.raises(ConfigurationError, match=".npz or .mat"):
        read_models(tmp_path / "m.txt")


def test_json_encoding():
    data = {"z": np.complex128(1 + 2j), "a": np.arange(3), "nan": float("nan"),
            "spec": Specification(0.1)}
    assert to_jsonable(data) == {"z": {"real": 1.0, "imag": 2.0}, "a": [0, 1, 2], "nan": None,
                                 "spec": {"min_damping_ratio": 0.1, "min_decay_rate": None,
                                          "max_pole_magnitude": None}}


def test_factored_transfer_function_has_one_form_and_the_dc_gain():
    from tcscframe.lti.transfer import factored_transfer_function

    # 3 (2 s + 1) / ((s^2 + s + 4)(0.1 s + 1)) = 0.75 (2 s + 1) / ((0.25 s^2 + 0.25 s + 1)
    # (0.1 s + 1)), written out as polynomials: every factor with unit constant term, so the
    # gain in front is the DC gain 3/4
    system = control.ss(control.tf([6, 3], np.polymul([1, 1, 4], [0.1, 1])))
    model = LinearModel(system.A, system.B, system.C, system.D)
    text = factored_transfer_function(model)
    gain, rest = text.split(" * ", 1)
    numerator, denominator = rest.split(" / ")
    assert gain == "0.75" and numerator == "(2 s + 1)"
    assert "(0.25 s^2 + 0.25 s + 1)" in denominator and "(0.1 s + 1)" in denominator
    assert abs(float(gain) - control.dcgain(system)) < 1e-9
    # a right-half-plane zero and a pole at the origin: signs written once, s as a factor
    system = control.ss(control.tf([-0.5, 1], [1, 0.2, 0]))
    text = factored_transfer_function(LinearModel(system.A, system.B, system.C, system.D))
    assert text == "5 * (-0.5 s + 1) / s (5 s + 1)"


def _log_of_factored(text: str, s: complex) -> complex:
    """log F(s) of a factored form ``K * (..)(..) / (..)`` (factors ``(a s^2 + b s + 1)``,
    ``(tau s + 1)`` or ``s``), evaluated factor by factor in logarithms (the factors of an
    order-300 controller overflow as a product). Written here from the format alone."""
    import re

    gain, rest = text.split(" * ", 1)
    numerator, denominator = rest.split(" / ")

    def polynomial(factor):
        total = 0j
        for term in factor.replace(" - ", " + -").split(" + "):
            term = term.strip()
            power = 2 if term.endswith("s^2") else 1 if term.endswith("s") else 0
            coefficient = term[:-3] if power == 2 else term[:-1] if power == 1 else term
            coefficient = coefficient.strip()
            value = 1.0 if coefficient in ("", "+") else -1.0 if coefficient == "-" \
                else float(coefficient)
            total += value * s ** power
        return total

    def log_side(side):
        total = 0j
        for factor in re.findall(r"\(([^)]*)\)|(?<![\w^])s(?![\w^])", side):
            total += np.log(polynomial(factor)) if factor else np.log(s)
        return total
    return np.log(complex(float(gain))) + log_side(numerator) - log_side(denominator)


def test_factored_transfer_function_of_a_high_order_controller_is_finite():
    """What was seen: a given controller of order 300 was reported as ``F(s) = nan * (...)``
    (the products over 300 poles overflowed). The factored form, evaluated factor by factor,
    equals ``C (sI - A)^-1 B`` (computed directly) at a test frequency."""
    from tcscframe.lti.transfer import factored_transfer_function

    rng = np.random.default_rng(4)
    order = 300
    d = 1.0 + 1e3 * rng.random(order)  # poles from -1 to -1001 1/s
    b, c = rng.standard_normal((order, 1)), rng.standard_normal((1, order))
    model = LinearModel(-np.diag(d), b, c, np.zeros((1, 1)))
    text = factored_transfer_function(model)
    assert "nan" not in text and "inf" not in text
    s0 = 3.0j
    direct = complex((c @ (b[:, 0] / (s0 + d)))[0])
    assert np.exp(_log_of_factored(text, s0)) == pytest.approx(direct, rel=1e-2)
