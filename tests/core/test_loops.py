"""``closed_loop`` against the textbook interconnection written out with numpy
(tests/support/independent.py), with feedthrough on both sides, signals matched by name in
any order, and the names, metadata and errors it promises."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.lti.loops import closed_loop
from tcscframe.types import LinearModel

from support.independent import closed_loop_matrix


def _plant(rng, n=5, with_feedthrough=True):
    return LinearModel(rng.standard_normal((n, n)) - 3 * np.eye(n), rng.standard_normal((n, 3)),
                       rng.standard_normal((2, n)),
                       0.1 * rng.standard_normal((2, 3)) if with_feedthrough else None,
                       input_names=("w", "u1", "u2"), output_names=("y1", "y2"),
                       name="vertex-1", metadata={"speed_states": {"x0": "area 1"}})


def _controller(rng, k=3):
    # inputs and outputs in another order than the plant's: matching is by name
    return LinearModel(rng.standard_normal((k, k)) - 2 * np.eye(k), rng.standard_normal((k, 2)),
                       rng.standard_normal((2, k)), 0.2 * rng.standard_normal((2, 2)),
                       input_names=("y2", "y1"), output_names=("u2", "u1"),
                       state_names=tuple(f"q{i}" for i in range(k)), name="K")


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("with_feedthrough", [True, False])
def test_closed_loop_is_the_textbook_interconnection(seed, with_feedthrough):
    rng = np.random.default_rng(seed)
    plant, controller = _plant(rng, with_feedthrough=with_feedthrough), _controller(rng)
    loop = closed_loop(plant, controller)
    assert np.allclose(loop.A, closed_loop_matrix(plant, controller), rtol=1e-12, atol=1e-12)
    # the open input w keeps its channel: B, C, D of the loop from w to y, by hand
    D, Dc = np.asarray(plant.D), np.asarray(controller.D)
    perm_u = [plant.input_names.index(n) for n in controller.output_names]
    perm_y = [plant.output_names.index(n) for n in controller.input_names]
    Dcf = np.zeros((3, 2))
    Dcf[np.ix_(perm_u, perm_y)] = Dc
    E = np.linalg.inv(np.eye(3) - Dcf @ D)
    assert np.allclose(loop.D, D @ E, atol=1e-12)
    assert np.allclose(loop.B[:plant.n_states], np.asarray(plant.B) @ E, atol=1e-12)
    assert loop.n_inputs == 3 and loop.n_outputs == 2


def test_positive_feedback_sign():
    """u = +K y: a static gain k on x' = -x + u, y = x gives x' = (k - 1) x."""
    plant = LinearModel([[-1.0]], [[1.0]], [[1.0]], input_names=("u",), output_names=("y",))
    gain = LinearModel(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[0.4]],
                       input_names=("y",), output_names=("u",))
    assert closed_loop(plant, gain).A.tolist() == [[-0.6]]


def test_names_and_metadata_are_kept():
    rng = np.random.default_rng(3)
    plant, controller = _plant(rng), _controller(rng)
    loop = closed_loop(plant, controller)
    assert loop.state_names == plant.state_names + ("controller.q0", "controller.q1",
                                                    "controller.q2")
    assert loop.input_names == plant.input_names and loop.output_names == plant.output_names
    assert loop.name == "vertex-1" and dict(loop.metadata) == dict(plant.metadata)


@pytest.mark.parametrize("field, names, message", [
    ("input_names", ("y1", "nope"), "controller inputs ['nope'] not found among ['y1', 'y2']"),
    ("output_names", ("u1", "nope"),
     "controller outputs ['nope'] not found among ['w', 'u1', 'u2']")])
def test_unmatched_signals_are_named(field, names, message):
    rng = np.random.default_rng(4)
    controller = _controller(rng).replace(**{field: names})
    with pytest.raises(ValueError) as error:
        closed_loop(_plant(rng), controller)
    assert str(error.value) == message


@pytest.mark.parametrize("with_feedthrough", [True, False])
def test_stacked_closed_loops_are_the_textbook_interconnection_of_each_plant(with_feedthrough):
    from tcscframe.lti.loops import closed_loop_state_matrices

    rng = np.random.default_rng(7)
    controller = _controller(rng)
    plants = [_plant(rng, with_feedthrough=with_feedthrough) for _ in range(4)]
    stacked = closed_loop_state_matrices(plants, controller)
    assert stacked.shape == (4, 8, 8)
    for plant, A in zip(plants, stacked):
        assert np.allclose(A, closed_loop_matrix(plant, controller), rtol=1e-12, atol=1e-12)


def test_stacked_closed_loops_refuse_plants_with_other_signals():
    from tcscframe.lti.loops import closed_loop_state_matrices

    rng = np.random.default_rng(8)
    plant = _plant(rng)
    other = LinearModel(plant.A, plant.B, plant.C, plant.D, input_names=("w", "u1", "u2"),
                        output_names=("y1", "y3"))
    with pytest.raises(ValueError, match="common signals"):
        closed_loop_state_matrices([plant, other], _controller(rng))
