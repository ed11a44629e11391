"""Results in a console or notebook: one-line reprs, small HTML tables (the numbers from the
objects themselves), the python-control view of a controller and the sign convention."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe import api
from tcscframe.display import percent
from tcscframe.record import RunRecord
from tcscframe.testing.synthetic import lqg_controller, synthetic_polytope
from tcscframe.types import Specification, damping_ratio


@pytest.fixture(scope="module")
def case():
    models = synthetic_polytope(n_states=10, n_vertices=3, seed=3)
    controller = lqg_controller(models[0])
    spec = Specification(min_damping_ratio=0.02)
    uncertainty = api.uncertainty_set(models)
    checked = api.verify(controller, uncertainty, spec, solver=None, interior_samples=30)
    return models, controller, checked


def test_percent_prints_no_negative_zero():
    assert percent(-0.0) == "0.00 %" and percent(-1e-9) == "0.00 %"
    assert percent(0.0985) == "9.85 %" and percent(None) == "-" and percent(np.nan) == "-"


def test_reprs_are_one_short_line(case):
    """What was seen: ~123 000 characters for a verification of a 10-state case."""
    models, controller, checked = case
    for value in (models[0], controller, checked, checked.points[0]):
        text = repr(value)
        assert "\n" not in text and len(text) < 400, (type(value).__name__, len(text))
    worst = min(damping_ratio(p.eigenvalues).min() for p in checked.points)
    assert percent(worst) in repr(checked)  # the number, from the eigenvalues themselves
    assert "10 states" in repr(models[0])


def test_html_summaries_are_small_tables(case):
    models, controller, checked = case
    html = checked._repr_html_()
    assert html.startswith("<table>") and len(html) < 2000
    assert "3 vertex, 30 interior" in html and "not run" in html  # solver=None: no LMI
    assert f"{controller.n_states}</td>" in controller._repr_html_()


def test_to_control_and_closed_loop_apply_positive_feedback(case):
    """``closed_loop`` equals python-control's ``feedback(G, K, sign=+1)`` on the channel the
    controller closes (an independent construction), and differs from the default sign."""
    import control

    models, controller, _ = case
    plant = models[0]
    K = controller.to_control()
    assert isinstance(K, control.StateSpace) and K.nstates == controller.order
    G = plant.to_control()[list(K.input_labels), list(K.output_labels)]
    ours = np.sort_complex(api.closed_loop(plant, controller).poles())
    theirs = np.sort_complex(control.feedback(G, K, sign=+1).poles())
    wrong = np.sort_complex(control.feedback(G, K).poles())
    assert np.allclose(ours, theirs, atol=1e-8 * max(1.0, np.abs(ours).max()))
    assert not np.allclose(ours, wrong, atol=1e-3)
    mixed = api.closed_loop(plant.to_control(), controller)  # a StateSpace in, one out
    assert isinstance(mixed, control.StateSpace)
    assert np.allclose(np.sort_complex(mixed.poles()), ours)


def test_plots_return_figures(case):
    from matplotlib.figure import Figure

    models, controller, checked = case
    figure = api.plot_eigenvalues(checked)
    assert isinstance(figure, Figure)
    points = figure.axes[0].lines[:len(checked.points)]
    assert [line.get_label() for line in points] == [p.name for p in checked.points]
    assert isinstance(api.plot_bode(controller), Figure)


def _record(**sections):
    """A minimal valid record of a run (``result.json``'s content) with ``sections``."""
    return RunRecord.model_validate({
        "schema_version": "1", "experiment": "x", "source": "x.yaml", "status": "ok",
        "timings_s": {"total": 1.5}, "software": {"python": "3", "tcscframe": "0"},
        "files": ["result.json"], **sections})


def test_a_run_record_prints_a_summary():
    check = {"certified": None, "min_damping_ratio": 0.0612, "meets_specification": True,
             "validation_model": {}, "validation_min_damping_ratio": 0.0431,
             "meets_specification_everywhere": False}
    record = _record(verification={"specification": {"min_damping_ratio": 0.05},
                                   "validation_model": {}, "controllers": {"full": check}})
    assert record.status == "ok" and record.verification.controllers["full"].certified is None
    assert "full controller: min damping 4.31 %" in repr(record)
    assert "<td style='text-align:left'>4.31 %" in record._repr_html_().replace(
        "min damping ", "")


def test_plot_damping_map_draws_one_panel_per_loop_in_percent():
    """From a map's record (as in result.json): one heat map per loop, values in %."""
    record = {"name": "loads", "n_points": 6, "specification_min_damping_ratio": 0.05,
              "executor": "in-process", "workers": 1, "wall_time_s": 0.1,
              "axes": [{"name": "L7", "set": ["loads.L7.p"], "values": [0.9, 1.0, 1.1]},
                       {"name": "L9", "set": ["loads.L9.p"], "values": [0.9, 1.1]}],
              "vertices": [{"name": "base", "coordinates": [1.0, 1.1]}],
              "min_damping_ratio": {"open loop": [[0.01, 0.02], [0.03, 0.04], [0.05, 0.06]],
                                    "reduced": [[0.06, 0.07], [0.08, 0.09], [0.1, 0.11]]},
              "least_damped_frequency_hz": {"open loop": [[0.6] * 2] * 3,
                                            "reduced": [[0.6] * 2] * 3},
              "worst": {"open loop": None, "reduced": None},
              "share_meeting_specification": {"open loop": 1 / 6, "reduced": 1.0}}
    figure = api.plot_damping_map(_record(maps={"loads": record}))  # a whole record: its map
    panels = [ax for ax in figure.axes if ax.get_title()]
    assert [ax.get_title() for ax in panels] == ["open loop", "reduced"]
    mesh = panels[1].collections[0]
    assert np.allclose(np.sort(mesh.get_array().ravel()), [6, 7, 8, 9, 10, 11])
