"""The warm-up thread of a run (tcscframe.run.warmup): its steps run, a failing one is
ignored, and the runner never forks a task while it is alive."""

from __future__ import annotations

import threading
import time

import pytest

from tcscframe.run.warmup import WarmUp


def test_every_step_runs_in_another_thread_and_a_failing_one_is_ignored():
    seen = []

    def fails():
        raise ImportError("no such module")

    warm = WarmUp([lambda: seen.append(threading.current_thread().name), fails,
                   lambda: seen.append("after")])
    warm.join()
    warm.join()  # idempotent
    assert seen == ["tcscframe-warm-up", "after"]


def _alive():
    return any(t.name == "tcscframe-warm-up" and t.is_alive() for t in threading.enumerate())


def test_no_task_is_forked_while_the_warm_up_runs(tmp_path, monkeypatch, write_yaml, registry):
    """Every task submitted after the run's first (the open-loop work before the design) finds
    the warm-up thread joined, and none outlives the run (a fork copies only the forking
    thread, with the import locks the other holds)."""
    if "dstab-lmi" not in registry.names("synthesiser"):
        pytest.skip("dstab-lmi not registered")
    from tcscframe.modelio import write_model
    from tcscframe import pipeline
    from tcscframe.pipeline import Progress, run_experiment
    from tcscframe.run import concurrent
    from tcscframe.testing.synthetic import synthetic_polytope

    files = [write_model(m, tmp_path / f"{m.name}.mat").name
             for m in synthetic_polytope(n_states=6, n_vertices=2, spread=0.02, seed=2)]
    case = write_yaml(f"""
        name: warm-up
        uncertainty:
          name: statespace
          parameters: {{files: {files}}}
        synthesis:
          name: dstab-lmi
          specification: {{min_damping_ratio: 0.05}}
        validation:
          interior_samples: 5
        outputs: {{figures: true, report: false}}
    """)
    alive_at_submit = []
    submit = concurrent.TaskPool.submit

    def watched(self, task):
        alive_at_submit.append(_alive())
        return submit(self, task)

    monkeypatch.setattr(concurrent.TaskPool, "submit", watched)
    # a warm-up that outlasts this small design: a submit that did not wait for it sees it
    monkeypatch.setattr(pipeline, "warm_up_steps", lambda _experiment: [
        lambda: time.sleep(1.0)])
    run_experiment(case, tmp_path / "out", progress=Progress(None), workers=2)
    assert len(alive_at_submit) >= 3 and not any(alive_at_submit)
    assert not _alive()
