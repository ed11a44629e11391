"""The imports the tasks after the design need, done by a thread while the design runs.

On the paper case the design's LMIs keep this process busy for 2-3 s, most of it inside
BLAS and LAPACK, which release the GIL, while the second core integrates the open-loop
simulation and then idles. The tasks that follow (lead-lag fits, closed-loop simulations,
figures) are forked from this process and need scipy.optimize, scipy.integrate and matplotlib
(together about a second of CPU to import); imported here by :class:`WarmUp` beside the design,
every worker forked afterwards finds them imported, and this process no longer imports them
while the workers compete with it for the cores. The scan of installed distributions for the
record (:func:`tcscframe.run.record.packages_distributions`) is done there too.

A fork must not happen while the thread runs (the child would inherit import locks held by a
thread it does not have): the runner calls :meth:`WarmUp.join` before it submits any task
after the design, and before leaving the run. The design imports nothing itself (measured on
the paper case), so the two threads do not wait on each other's imports. A step that fails is
ignored: the task that needs the module imports it again and raises there, where the error
belongs.
"""

from __future__ import annotations

import importlib
import threading
from functools import partial
from typing import Callable, Sequence


def warm_up_steps(experiment) -> list[Callable[[], object]]:
    """What the stages after the design will import in this process or its workers, for the
    sections ``experiment`` has."""
    from .outputs import prepare_figures
    from .record import packages_distributions

    steps: list[Callable[[], object]] = []
    if experiment.synthesis is not None or experiment.controller is not None:
        steps.append(partial(importlib.import_module, "scipy.optimize"))  # lead-lag fits
    if experiment.simulation is not None:
        steps.append(partial(importlib.import_module, "scipy.integrate"))
    if experiment.outputs.figures:
        steps.append(prepare_figures)
    steps.append(packages_distributions)
    return steps


class WarmUp:
    """Run ``steps`` (zero-argument callables) one after the other in a daemon thread, started
    at once; :meth:`join` waits for them (idempotent)."""

    def __init__(self, steps: Sequence[Callable[[], object]]):
        self._steps = list(steps)
        self._thread = threading.Thread(target=self._run, name="tcscframe-warm-up",
                                        daemon=True)
        self._thread.start()

    def _run(self) -> None:
        for step in self._steps:
            try:
                step()
            except Exception:  # noqa: BLE001 - done again, and raised, where it is needed
                pass

    def join(self) -> None:
        """Wait until every step is done."""
        self._thread.join()


__all__ = ["WarmUp", "warm_up_steps"]
