"""Operating-point grids (expansion, file:line errors) and robustness maps (values checked
against the pipeline's own linearisation and verification, same map on every executor)."""

from __future__ import annotations

import json
import textwrap

import numpy as np
import pytest

from tcscframe.errors import ConfigurationError
from tcscframe.pipeline import Pipeline
from tcscframe.schema import load_experiment
from tcscframe.run.executors import make_executor
from tcscframe.run.maps import run_map

HEAD = """\
name: grid-test
plant:
  name: kundur-two-area
  parameters: {variant: full}
lineariser: {name: analytic}
uncertainty: {name: polytope}
"""


def write(tmp_path, body, name="exp.yaml"):
    path = tmp_path / name
    path.write_text(HEAD + textwrap.dedent(body), encoding="utf-8")
    return path


def line_of(path, text):
    return next(k for k, line in enumerate(path.read_text().splitlines(), 1) if text in line)


def test_grid_expands_in_place_with_generated_names(tmp_path):
    path = write(tmp_path, """\
        operating_points:
          - name: base
          - grid:
              L7: {set: [loads.L7.p, loads.L7.q], from: 0.9, to: 1.1, num: 3}
              L9: {set: loads.L9.p, values: [0.95, 1.05]}
            parameters: {loads: {L9: {q: 1.0}}}
          - name: last
            parameters: {loads: {L7: {p: 1.2}}}
        """)
    experiment = load_experiment(path).experiment
    names = [op.name for op in experiment.operating_points]
    assert names == ["base", "L7=0.9/L9=0.95", "L7=0.9/L9=1.05", "L7=1/L9=0.95",
                     "L7=1/L9=1.05", "L7=1.1/L9=0.95", "L7=1.1/L9=1.05", "last"]
    second = experiment.operating_points[2].parameters
    assert second == {"loads": {"L9": {"q": 1.0, "p": 1.05}, "L7": {"p": 0.9, "q": 0.9}}}


def test_an_error_after_a_grid_keeps_its_own_line(tmp_path):
    path = write(tmp_path, """\
        operating_points:
          - grid:
              L7: {set: loads.L7.p, values: [0.9, 1.1]}
          - name: broken
            parameters: {loads: {L7: {p: -1.0}}}
        """)
    with pytest.raises(ConfigurationError) as info:
        load_experiment(path)
    (file, line, where, _message), = info.value.issues
    assert where.startswith("operating_points.2.parameters")
    assert line == line_of(path, "p: -1.0")


@pytest.mark.parametrize("axis, fragment", [
    ("{set: loads.L7.p, from: 0.9, to: 1.1}", "missing: num"),
    ("{set: loads.L7.p, from: 0.9, to: 1.1, num: 3, values: [1.0]}", "not both"),
    ("{set: loads.L7.p, value: [1.0]}", "unknown key"),
    ("loads.L7.p", "a grid axis is"),
])
def test_grid_syntax_errors_carry_file_and_line(tmp_path, axis, fragment):
    path = write(tmp_path, f"""\
        operating_points:
          - name: base
          - grid:
              L7: {axis}
        """)
    with pytest.raises(ConfigurationError) as info:
        load_experiment(path)
    messages = info.value.format_lines()
    assert any(fragment in m for m in messages), messages
    file, line = messages[0].split(":")[:2]
    assert file == str(path) and int(line) == line_of(path, "L7:")


def test_generated_points_are_checked_by_the_plant(tmp_path):
    path = write(tmp_path, """\
        operating_points:
          - grid:
              L7: {set: loads.L7.x, values: [0.9, 1.1]}
        """)
    with pytest.raises(ConfigurationError) as info:
        load_experiment(path)
    assert all(issue[1] == line_of(path, "grid:") for issue in info.value.issues)
    assert any("x" in issue[2] or "x" in issue[3] for issue in info.value.issues)


def test_repeated_generated_names_are_an_error(tmp_path):
    path = write(tmp_path, """\
        operating_points:
          - grid:
              L7: {set: loads.L7.p, values: [0.91, 0.92]}
            name: "L7={L7:.1f}"
        """)
    with pytest.raises(ConfigurationError, match="repeated names"):
        load_experiment(path)


MAP_CASE = """\
name: map-test
plant:
  name: kundur-two-area
  parameters: {variant: design, washout: false}
lineariser: {name: analytic}
operating_points:
  - name: base
  - name: case-2
    parameters: {loads: {L7: {p: 1.1, q: 1.1}, L9: {p: 1.1, q: 1.1}}}
  - name: case-4
    parameters: {loads: {L7: {p: 1.1, q: 1.1}, L9: {p: 0.9, q: 0.9}}}
uncertainty: {name: polytope}
controller:
  gain: 0.003845
  factors:
    - {num: [4.0, 0.0], den: [4.0, 1.0]}
    - {num: [2.5556e-6, 1.0], den: [0.6959, 1.0]}
validation: {lmi: false, interior_samples: 0, specification: {min_damping_ratio: 0.05}}
maps:
  - name: loads
    grid:
      L7: {set: [loads.L7.p, loads.L7.q], from: 0.9, to: 1.1, num: 3, unset: 1.0}
      L9: {set: [loads.L9.p, loads.L9.q], values: [0.9, 1.0, 1.1], unset: 1.0}
"""


@pytest.fixture(scope="module")
def mapped(tmp_path_factory):
    path = tmp_path_factory.mktemp("map") / "map.yaml"
    path.write_text(MAP_CASE, encoding="utf-8")
    pipeline = Pipeline(load_experiment(path))
    state = pipeline.run()
    return pipeline, pipeline.record(state)


def test_map_agrees_with_the_pipelines_own_linearisation(mapped):
    pipeline, result = mapped
    record = result.maps["loads"]
    zeta = np.asarray(record.min_damping_ratio["open loop"])
    closed = np.asarray(record.min_damping_ratio["full"])
    assert zeta.shape == (3, 3)
    # (L7, L9) = (1, 1) is 'base', (1.1, 1.1) 'case-2', (1.1, 0.9) 'case-4'
    for name, (i, j) in {"base": (1, 1), "case-2": (2, 2), "case-4": (2, 0)}.items():
        assert zeta[i, j] == pytest.approx(
            result.operating_points[name].open_loop.min_damping_ratio, abs=1e-10)
        vertex = result.verification.controllers["full"].vertices[name]
        assert closed[i, j] == pytest.approx(vertex.min_damping_ratio, abs=1e-10)
    assert [v.coordinates for v in record.vertices] == [[1.0, 1.0], [1.1, 1.1], [1.1, 0.9]]
    worst = record.worst["open loop"]
    assert worst.min_damping_ratio == pytest.approx(np.min(zeta))
    i, j = np.unravel_index(np.argmin(zeta), zeta.shape)  # the worst point's coordinates
    assert worst.coordinates == {record.axes[0].name: record.axes[0].values[i],
                                 record.axes[1].name: record.axes[1].values[j]}
    json.dumps(record.model_dump(mode="json"))  # JSON-able as it is


def test_map_is_the_same_on_every_executor(mapped):
    pipeline, result = mapped
    spec = pipeline.experiment.maps[0]
    reference = result.maps["loads"]
    for name in ("process", "dask"):
        executor = make_executor(name, 2)
        try:
            record = run_map(pipeline.context, spec, pipeline.controllers(),
                             pipeline.specification(), executor).as_dict()
        finally:
            executor.close()
        assert record["executor"] == name and record["workers"] == 2
        assert record["min_damping_ratio"] == reference.min_damping_ratio
        assert record["least_damped_frequency_hz"] == reference.least_damped_frequency_hz


def _panels(figure):
    """The heat-map panels of a map figure (the colour bar's axes have no title)."""
    return [ax for ax in figure.axes if ax.get_title()]


def _contours(ax):
    from matplotlib.contour import ContourSet

    return [c for c in ax.collections if isinstance(c, ContourSet)]


def test_map_figure_and_report(mapped, tmp_path):
    """The figure shows the recorded grid itself (each panel's colours are the minimum
    damping in per cent of its loop, checked above against the pipeline's own
    linearisation), and the report's table quotes the worst point of each loop and the share
    of the grid meeting 5 %, recounted here from the grid."""
    from tcscframe.report.plots import plot_damping_map
    from tcscframe.run.outputs import write_outputs

    pipeline, result = mapped
    record = result.maps["loads"]
    figure = plot_damping_map(record)  # what map_figure saves as map-loads.png
    panels = _panels(figure)
    assert [ax.get_title() for ax in panels] == ["open loop", "full"]
    for ax in panels:
        [mesh] = [c for c in ax.collections if c.__class__.__name__ == "QuadMesh"]
        zeta = np.asarray(record.min_damping_ratio[ax.get_title()])
        assert np.allclose(np.asarray(mesh.get_array()).reshape(3, 3), 100 * zeta.T)
        marks = [line.get_xydata()[0].tolist() for line in ax.get_lines()]
        assert marks == [[1.0, 1.0], [1.1, 1.1], [1.1, 0.9]]
    write_outputs(pipeline.state, result, tmp_path)
    report = (tmp_path / "report.md").read_text()
    assert "Robustness maps" in report and "map-loads.png" in report
    for label in ("open loop", "full"):
        zeta = np.asarray(record.min_damping_ratio[label])
        share = 100 * np.mean(zeta >= 0.05)
        assert f"| {label} | {100 * zeta.min():.2f} |" in report
        assert f"| {share:.1f} |" in report


def test_map_figure_draws_the_specification_contour(tmp_path):
    """Damping linear in x crossing 5 % at x = 1: the 5 % contour is the straight line x = 1
    across the whole y range, labelled '5 %'; a panel entirely above the specification has no
    contour (there is nothing to separate)."""
    from tcscframe.record import RobustnessMap
    from tcscframe.report.plots import plot_damping_map

    x = np.linspace(0.9, 1.1, 5)
    zeta = 0.05 + 0.2 * (1.0 - x)[:, None] + 0.0 * x[None, :]   # crosses 5 % at x = 1
    grids = {"open loop": zeta, "above": zeta + 0.1}
    record = RobustnessMap(
        name="synthetic", n_points=25, specification_min_damping_ratio=0.05,
        executor="in-process", workers=1, wall_time_s=0.0,
        axes=[{"name": name, "set": [f"{name}.p"], "values": x.tolist()} for name in "ab"],
        min_damping_ratio={k: v.tolist() for k, v in grids.items()},
        least_damped_frequency_hz={k: np.full_like(v, 0.6).tolist() for k, v in grids.items()},
        worst={k: None for k in grids},
        share_meeting_specification={k: float(np.mean(v >= 0.05)) for k, v in grids.items()},
        vertices=[{"name": "v", "coordinates": [1.0, 1.0]}])
    figure = plot_damping_map(record)
    crossing, above = _panels(figure)
    [contour] = _contours(crossing)
    assert list(contour.levels) == [5.0]
    vertices = np.vstack([path.vertices for path in contour.get_paths() if len(path.vertices)])
    assert np.allclose(vertices[:, 0], 1.0, atol=1e-9)
    assert vertices[:, 1].min() == pytest.approx(0.9)
    assert vertices[:, 1].max() == pytest.approx(1.1)
    assert crossing.texts and all(label.get_text() == "5 %" for label in crossing.texts)
    assert _contours(above) == []


def test_a_huge_map_is_validated_quickly_and_refused_before_any_work(tmp_path, capsys):
    """What was seen: a 1000 x 1000 map took 18 s and 1.37 GB in ``validate`` (every point was
    expanded to check the first), and ``run`` printed its size and then nothing for 240 s.
    Now ``validate`` checks one point and counts the points from the axes (refused at the
    line of ``maps`` beyond limits.map_points), and ``run`` refuses the map before any work,
    saying how many points it has; ``--limit`` lets it through."""
    import tracemalloc

    from tcscframe.cli import main
    from tcscframe.errors import ConfigurationError
    from tcscframe.limits import Limits, WorkLimitError, check_experiment

    text = MAP_CASE.replace("from: 0.9, to: 1.1, num: 3", "from: 0.9, to: 1.1, num: 1000")
    text = text.replace("values: [0.9, 1.0, 1.1]", "from: 0.9, to: 1.1, num: 1000")
    path = tmp_path / "huge.yaml"
    path.write_text(text, encoding="utf-8")
    maps_line = text.splitlines().index("maps:") + 1
    tracemalloc.start()
    with pytest.raises(ConfigurationError) as refused:
        load_experiment(path)
    loaded = load_experiment(path, limits={"map_points": "1000000"})
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 50e6  # bytes: the grid is never expanded at validate
    [line] = refused.value.format_lines()
    assert line.startswith(f"{path}:{maps_line}: maps: ") and "1000000 operating points" in line
    assert loaded.experiment.maps[0].shape == (1000, 1000)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    line = [e for e in capsys.readouterr().err.splitlines() if not e.startswith("[")]
    assert len(line) == 1 and "1000000 operating points" in line[0]
    assert "--limit map_points=" in line[0] and not (tmp_path / "out").exists()
    check_experiment(loaded.experiment, Limits(map_points=1_000_000))  # raised: allowed
    with pytest.raises(WorkLimitError):
        check_experiment(loaded.experiment, Limits(map_points=999_999))
