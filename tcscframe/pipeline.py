"""The runner: the stages an experiment names, in order, into one typed state.

Stages (each runs when its section is in the experiment; one module each in
:mod:`tcscframe.run`):

1. ``linearise`` — plant equilibrium and linear model at each operating point;
2. ``uncertainty`` — the uncertainty set from those models and/or files;
3. ``design`` — synthesis (or a given controller);
4. ``reduce`` — order reduction, order selection, comparison of reducers;
5. ``verify`` — every controller on the uncertainty set (LMI certificate, vertices, interior
   samples) and on the validation model at every operating point (closed-loop modes);
6. ``simulate`` — nonlinear time responses, open and closed loop.

Data flows one way: each stage reads the outputs of earlier ones and returns its own
(:class:`~tcscframe.run.state.RunState`); the record (``result.json``) is built once from the
finished state (:func:`~tcscframe.run.record.build_record`), and
:func:`~tcscframe.run.outputs.write_outputs` writes it with the figures, controller files and time
series into one folder, atomically.
"""

from __future__ import annotations

import logging
import os
import time
from functools import partial
from pathlib import Path
from typing import TextIO

from .errors import InfeasibleError, NumericalError, TcscframeError
from .record import RunRecord
from .registry import Registry, get_registry
from .run.concurrent import TaskPool, default_workers
from .run.deploy import deployment_tasks
from .run.outputs import model_figure_tasks, prepare_figures, simulation_figure_tasks
from .run.design import design
from .run.linearise import linearise
from .run.record import build_record, packages_distributions
from .run.reduce import reduce
from .run.simulate import simulation_outcome, simulation_tasks
from .run.state import ControllerKind, Linearisation, RunContext, RunState, RunStatus
from .run.uncertainty import build_uncertainty
from .run.verify import verification_outcome, verification_tasks
from .schema import LoadedExperiment, load_experiment
from .types import LinearModel, Specification


#: The logger of tcscframe's progress lines (one record per stage message, level INFO): the
#: command line shows them on stderr (``-q`` hides them, ``-v`` adds DEBUG records); in a
#: script or notebook, configure it like any other logger.
logger = logging.getLogger("tcscframe")


class Progress:
    """Stage messages with the elapsed time, as records of :data:`logger` (``stream=None``:
    none at all; a stream object: printed to it instead)."""

    #: the default: records of the ``tcscframe`` logger
    STDERR = "stderr"

    def __init__(self, stream: TextIO | str | None = STDERR):
        self.stream = stream
        self.start = time.perf_counter()

    def __call__(self, message: str) -> None:
        if self.stream is None:
            return
        line = f"[{time.perf_counter() - self.start:7.2f} s] {message}"
        if self.stream == self.STDERR:
            logger.info(line)
        else:
            print(line, file=self.stream, flush=True)


def resolved_specification(experiment) -> Specification | None:
    """The region every stage uses: the synthesis section's, else the validation section's
    (required there when there is no synthesis, see :mod:`tcscframe.schema`); None for a run
    that designs and verifies nothing."""
    spec = None
    if experiment.synthesis is not None:
        spec = experiment.synthesis.specification
    elif experiment.validation is not None:
        spec = experiment.validation.specification
    if spec is None:
        return None
    return Specification(spec.min_damping_ratio, spec.min_decay_rate, spec.max_pole_magnitude)


class Pipeline:
    """Runs one loaded experiment; :meth:`run` returns the finished :class:`RunState`."""

    def __init__(self, loaded: LoadedExperiment, registry: Registry | None = None,
                 progress: Progress | None = None, workers: int | None = None):
        self.loaded = loaded
        #: processes for the concurrent tasks of verify and simulate (None: the default of
        #: :func:`tcscframe.run.concurrent.default_workers`; 1: one after the other)
        self.workers = workers
        self.experiment = loaded.experiment
        self.registry = registry or get_registry()
        self.context = RunContext(loaded, self.registry, progress or Progress(None))
        self.progress = self.context.progress
        self._linearisation: Linearisation | None = None
        #: the state of the run in progress (what the maps stage reads)
        self.state: RunState | None = None
        #: the stage in progress (for the message of a time limit)
        self.stage = "start"
        #: the run's worker pool while :meth:`run` runs
        #: (:class:`~tcscframe.run.concurrent.TaskPool`)
        self.pool: TaskPool | None = None
        #: tasks submitted before the stage that collects them (the open-loop simulation
        #: before the design; the full controller's simulation, verification and deployable
        #: forms before the reduction), by ``(stage, run label or role)``: pool handles
        self._early_tasks: dict = {}
        #: the validation models, linearised with the full controller's verification task,
        #: and the seconds that took (counted in the ``verify`` stage's work)
        self._validation_models: tuple | None = None
        self._setup_s = 0.0

    def specification(self) -> Specification | None:
        return resolved_specification(self.experiment)

    def linearisation(self) -> Linearisation:
        """The design plant's equilibria and linear models (computed once)."""
        if self._linearisation is None:
            self._linearisation = linearise(self.context)
        return self._linearisation

    def design_models(self) -> tuple[LinearModel, ...]:
        """The linear models of the experiment's plant at its operating points: what
        benchmarks and studies take as "the case's polytope"."""
        return self.linearisation().models

    def controllers(self) -> dict[str, LinearModel]:
        """The controllers of the run so far by label (``full``, ``reduced``,
        ``reduced:<reducer>``), for the robustness maps."""
        if self.state is None:
            return {}
        return {role.label: c for role, c in self.state.controllers().items()}

    def run(self) -> RunState:
        exp = self.experiment
        state = self.state = RunState(exp, self.specification())
        context = self.context

        def do_linearise():
            state.linearisation = self.linearisation()

        def do_siting():
            from .analysis.targets import ModeSelector
            from .run.siting import site

            spec = exp.siting
            selectors = None
            if spec.band_hz is not None or spec.kind is not None:
                selectors = (ModeSelector(spec.band_hz, spec.kind),)
            state.siting = site(context, spec.inputs, spec.outputs, selectors=selectors,
                                max_damping=spec.max_damping, pairing=spec.pairing,
                                reach_fraction=spec.reach_fraction,
                                sites_per_mode=spec.sites_per_mode)

        def do_uncertainty():
            state.uncertainty = build_uncertainty(context, state.linearisation)

        def do_design():
            state.design = design(context, state.uncertainty, state.specification)
            if not state.design.feasible:
                state.status = RunStatus.INFEASIBLE

        def do_reduce():
            state.reduction = reduce(context, state.design.controller, state.uncertainty,
                                     state.specification, state.backend())

        def do_maps():
            from .run.maps import run_maps

            state.maps = run_maps(context, self.controllers(), state.specification)

        def no_follow_up():
            pass

        # (name, wanted, stage, follow-up): the follow-up submits the tasks the stage's
        # output allows to the pool, outside the stage's time
        stages = [("linearise", exp.plant is not None, do_linearise, no_follow_up),
                  ("siting", exp.siting is not None, do_siting, no_follow_up),
                  ("uncertainty", True, do_uncertainty, no_follow_up),
                  ("design", exp.synthesis is not None or exp.controller is not None, do_design,
                   lambda: self._start_full_controller_tasks(state)),
                  ("reduce", exp.reduction is not None, do_reduce, no_follow_up),
                  # the verify and simulate stages: their independent tasks, side by side
                  ("verify+simulate (wall)",
                   exp.validation is not None or exp.simulation is not None,
                   lambda: self._verify_and_simulate(state), no_follow_up),
                  ("maps", bool(exp.maps), do_maps, no_follow_up)]
        started = time.perf_counter()
        with TaskPool(self.workers) as self.pool:
            self._start_open_loop_tasks(state)
            for name, wanted, stage, follow_up in stages:
                if not wanted:
                    continue
                self.stage = name
                t0 = time.perf_counter()
                numerical_guard(name, stage)
                state.timings_s[name] = time.perf_counter() - t0
                if state.status is RunStatus.INFEASIBLE:
                    break
                follow_up()
        self.pool, self._early_tasks, self._validation_models = None, {}, None
        self._setup_s = 0.0
        state.timings_s["total"] = time.perf_counter() - started
        return state

    def _start_open_loop_tasks(self, state: RunState) -> None:
        """Submit the simulations that need no controller (the open loop) to the pool before
        anything else: a worker integrates them while this process solves the design's LMIs
        (a second core is otherwise idle until the design is done). Any error in setting them
        up is left for the ``simulate`` stage to raise where it always did. (The open-loop
        eigenvalue map is not drawn there: that worker would import matplotlib for it, half a
        second of CPU that this process spends again for the other figures.)"""
        exp = self.experiment
        if exp.plant is None or exp.simulation is None:
            return
        try:
            tasks = simulation_tasks(self.context, {})
        except Exception:  # noqa: BLE001 - raised again, in its stage, by simulation_tasks
            return
        self._early_tasks.update((("simulate", label), self.pool.submit(partial(
            numerical_guard, "simulate", task))) for label, task in tasks.items())

    def _start_full_controller_tasks(self, state: RunState) -> None:
        """Submit the tasks of the designed controller (its closed-loop simulation, its
        verification, its deployable forms) as soon as the design returns it, before the
        reduction: the workers run them while this process reduces it (otherwise both cores
        but this one wait for the reduction). Only the stages of the experiment, and only the
        full controller's tasks; any error in setting them up is left for the
        ``verify+simulate`` stage, which sets them up again and raises it where it always
        did."""
        exp, context, pool = self.experiment, self.context, self.pool
        full = {role: c for role, c in state.controllers().items()
                if role.kind is ControllerKind.FULL}
        if not full or (exp.validation is None and exp.simulation is None):
            return

        def simulations():
            return simulation_tasks(context, full) if exp.simulation is not None else {}

        def verifications():
            if exp.validation is None:
                return {}
            t0 = time.perf_counter()
            self._validation_models, tasks = self._verification_tasks(state, full)
            self._setup_s = time.perf_counter() - t0
            return tasks

        from .deadline import TimeLimitError

        # the longest first (they start in order): the simulation, then the verification
        for stage, tasks in (("simulate", simulations), ("verify", verifications),
                             ("deploy", lambda: deployment_tasks(exp.outputs, state))):
            try:
                tasks = tasks()
            except TimeLimitError:  # the run's deadline stops it wherever it is
                raise
            except Exception:  # noqa: BLE001 - raised again, in its stage, by the same call
                return
            for key, task in tasks.items():
                if (stage, key) not in self._early_tasks:
                    self._early_tasks[(stage, key)] = pool.submit(
                        partial(numerical_guard, stage, task))

    def _verification_tasks(self, state: RunState, controllers):
        """:func:`~tcscframe.run.verify.verification_tasks` of ``controllers`` with the run's
        design certificate (the validation models linearised once, by the first call)."""
        result = state.design.result
        certificate = None if result is None else result.certificate
        verdict = result is not None and bool(
            result.diagnostics.get("certificate_is_verification"))
        return verification_tasks(self.context, controllers, state.uncertainty,
                                  state.specification, state.backend(), certificate, verdict,
                                  models=self._validation_models)

    def _verify_and_simulate(self, state: RunState) -> None:
        """The ``verify`` and ``simulate`` stages, and the deployable forms of every
        controller: one task per controller to verify, per simulation and per controller's
        deployable forms, run concurrently on the run's pool
        (:class:`tcscframe.run.concurrent.TaskPool`, ``workers`` processes; the open-loop
        simulation was submitted before the design). ``timings_s`` gets each stage's work (the
        sum of its tasks' times, which may exceed the wall time they took together); the runner
        adds their wall time as ``verify+simulate (wall)``."""
        exp, context, pool = self.experiment, self.context, self.pool
        handles, work = {}, {}
        verifications, simulations = {}, {}
        if exp.validation is not None:
            t0 = time.perf_counter()
            models, verifications = numerical_guard("verify", lambda: self._verification_tasks(
                state, state.controllers()))
            work["verify"] = time.perf_counter() - t0 + self._setup_s
        if exp.simulation is not None:
            t0 = time.perf_counter()
            simulations = numerical_guard("simulate", lambda: simulation_tasks(
                context, state.controllers()))
            work["simulate"] = time.perf_counter() - t0
        deployments = deployment_tasks(exp.outputs, state)
        if deployments:
            work["deploy"] = 0.0
        # the longest first (they start in order): simulations, then verifications; a task
        # submitted earlier (the open loop, the full controller's) is not submitted again
        for stage, tasks in (("simulate", simulations), ("verify", verifications),
                             ("deploy", deployments)):
            for key, task in tasks.items():
                handles[(stage, key)] = self._early_tasks.get((stage, key))
                if handles[(stage, key)] is None:
                    handles[(stage, key)] = pool.submit(partial(numerical_guard, stage, task))
        figures = {}
        if exp.outputs.figures:
            # the figure tasks forked from here on find matplotlib imported (while the
            # workers above run), instead of importing it each
            prepare_figures()
            pool.poll()  # the workers that finished meanwhile take the next tasks
            if exp.validation is not None:
                figures.update((key, pool.submit(task)) for key, task
                               in model_figure_tasks(state, models).items())
        packages_distributions()  # for the record, while the workers run
        pool.poll()
        done = {key: pool.result(handle) for key, handle in handles.items()
                if key[0] == "simulate"}
        if exp.simulation is not None:
            state.simulation = simulation_outcome(
                context, {label: done[("simulate", label)] for label in simulations},
                state.controllers())
            for key, task in simulation_figure_tasks(state).items():
                figures[key] = pool.submit(task)
        done.update((key, pool.result(handle)) for key, handle in handles.items())
        for (stage, _key), handle in handles.items():
            work[stage] += pool.seconds(handle)
        if exp.validation is not None:
            state.verification = verification_outcome(
                state.specification, models,
                {role: done[("verify", role)] for role in verifications})
        if deployments:
            state.deployment = {label: done[("deploy", label)] for label in deployments}
        state.rendered_figures.update((key, pool.result(handle))
                                      for key, handle in figures.items())
        work["figures"] = sum(pool.seconds(handle) for handle in figures.values())
        state.timings_s.update(work)

    def record(self, state: RunState) -> RunRecord:
        """The record of a finished run (``result.json``), with the names of the files the
        writer produces."""
        from .run.outputs import plan_outputs

        return build_record(self.context, state, plan_outputs(state))


#: Set to 1 to let a stage's numerical exception through with its traceback.
DEBUG_ENV = "TCSCFRAME_DEBUG"

#: The numerical libraries whose ``ValueError`` is about the numbers they were given (scipy's
#: "array must not contain infs or NaNs"), not about how they were called by us.
NUMERICAL_LIBRARIES = ("numpy", "scipy")


def is_numerical_failure(exc: BaseException) -> bool:
    """Whether ``exc`` is a numerical failure on the data rather than a bug: an
    :class:`ArithmeticError` (overflow, :class:`FloatingPointError`, tcscframe's
    :class:`NumericalError`), a :class:`numpy.linalg.LinAlgError` (scipy.linalg's is the same
    class), or a ``ValueError`` raised inside numpy or scipy themselves (the innermost frame of
    its traceback is theirs). A ``ValueError`` raised by tcscframe's or a plugin's own code (a
    wrong call, mismatched names) is a bug and is not one."""
    import numpy as np

    if isinstance(exc, (ArithmeticError, np.linalg.LinAlgError)):
        return True
    if not isinstance(exc, ValueError) or exc.__traceback__ is None:
        return False
    tb = exc.__traceback__
    while tb.tb_next is not None:
        tb = tb.tb_next
    module = str(tb.tb_frame.f_globals.get("__name__", ""))
    return module.split(".")[0] in NUMERICAL_LIBRARIES


def numerical_guard(name: str, stage):
    """Run ``stage()``; a numerical failure (:func:`is_numerical_failure`: overflow to
    inf/NaN, a singular matrix) on numbers that validated — finite but absurd, such as 1e308
    coefficients — becomes a :class:`NumericalError` naming the stage instead of a traceback.
    Errors of tcscframe pass unchanged, and so does every other exception (a bug keeps its
    traceback and is reported as an internal error by the CLI); ``TCSCFRAME_DEBUG=1`` passes
    numerical failures unchanged too."""
    try:
        return stage()
    except TcscframeError:
        raise
    except (ArithmeticError, ValueError) as exc:  # np.linalg.LinAlgError is a ValueError
        if not is_numerical_failure(exc) or os.environ.get(DEBUG_ENV, "") not in ("", "0"):
            raise
        raise NumericalError(
            f"stage {name!r} failed numerically: {type(exc).__name__}: {exc}. Check the "
            f"magnitudes in the experiment and its model files; {DEBUG_ENV}=1 shows the "
            f"traceback") from exc


def execute(loaded: LoadedExperiment, folder, workers: int | None = None,
            registry: Registry | None = None, progress: Progress | None = None,
            limits=None) -> tuple[RunState, RunRecord]:
    """Run ``loaded`` and write its record, report and files into ``folder`` (an existing,
    empty staging folder): the one run sequence of ``tcscframe run``, the API and every study
    combination. Returns the finished state and the record (:class:`~tcscframe.record.RunRecord`,
``result.json``'s content).

    ``limits`` (default: the experiment's ``limits:`` section, :mod:`tcscframe.limits`) are
    checked before any work and hold for every stage; ``max_wall_time`` stops the run
    wherever it is (:mod:`tcscframe.deadline`). An :class:`OSError` while writing (a full
    disk) is an :class:`~tcscframe.outdir.OutputWriteError` naming the file.

    Our matrices are small (tens to a few hundred rows): BLAS worker threads buy nothing and, on
    shared machines, spin against other jobs (measured 10-130x slower SVDs and LMI solves).
    They are limited to one for the run only, not for the caller's process.
    """
    from threadpoolctl import threadpool_limits

    from .deadline import deadline
    from .limits import applied, check_experiment
    from .outdir import writing_results
    from .run.outputs import write_outputs

    limits = loaded.experiment.limits if limits is None else limits
    check_experiment(loaded.experiment, limits)
    pipeline = Pipeline(loaded, registry, progress, workers)
    with applied(limits), threadpool_limits(limits=1, user_api="blas"), \
            deadline(limits.max_wall_time, lambda: pipeline.stage, folder):
        state = pipeline.run()
        pipeline.stage = "write"
        record = pipeline.record(state)
        with writing_results(folder):  # a full disk is one line, not a traceback
            write_outputs(state, record, Path(folder), workers)
    return state, record


def run_experiment(path, out_dir, registry: Registry | None = None,
                   progress: Progress | None = None, force: bool = False,
                   workers: int | None = None, limits: dict | None = None):
    """Load, validate and run an experiment; write ``result.json`` and the report into
    ``out_dir`` atomically (see :mod:`tcscframe.outdir` for when an existing ``out_dir`` is
    replaced; ``force`` replaces a tcscframe folder of another experiment). ``workers``: processes
    for the independent tasks of the verify and simulate stages (default
    :func:`tcscframe.run.concurrent.default_workers`, ``TCSCFRAME_WORKERS``; 1: serial).
    ``limits``: values that replace those of the experiment's ``limits:`` section
    (``--limit NAME=VALUE``). Returns the record (:class:`~tcscframe.record.RunRecord`, the
    content of ``result.json``).

    Raises
    ------
    ConfigurationError
        Invalid experiment (nothing is written).
    OutputFolderError
        ``out_dir`` is refused or cannot be written (checked before any work).
    WorkLimitError
        A step would exceed the limits (checked before any work, or as its size is known).
    TimeLimitError
        The run took longer than ``limits.max_wall_time``.
    InfeasibleError
        The design was infeasible; ``out_dir`` then holds the complete record of the attempt.
    """
    from .outdir import check_output_folder, output_folder

    registry = registry or get_registry()
    workers = default_workers() if workers is None else workers  # a bad setting: before any work
    from .limits import check_experiment, raised

    loaded = load_experiment(path, registry, limits)  # the sizes the file gives: at their line
    name = loaded.experiment.name
    run_limits = raised(loaded.experiment.limits, limits)
    check_experiment(loaded.experiment, run_limits)
    check_output_folder(out_dir, name, force)
    progress = progress or Progress()
    with output_folder(out_dir, name, force, warn=progress) as staging:
        state, record = execute(loaded, staging, workers, registry, progress, run_limits)
    progress(f"wrote {Path(out_dir) / 'result.json'}")
    if state.status is RunStatus.INFEASIBLE:
        message = getattr(record.design, "message", "")
        raise InfeasibleError(f"design infeasible: {message} "
                              f"(record in {out_dir})", stage="design", status="infeasible")
    return record
