"""The ``coordinated`` synthesiser: damping controllers of several devices designed together for
the engineer's specification, by eigenvalue optimisation over a structured controller.

Structures and block forms are those of :mod:`.structure`: **decentralised** (each device from
its own local signal, a block-diagonal controller) or **wide-area** (one MIMO block from every
device's signal to every device's input); each block a washout with ``stages`` lead-lag stages
and a gain (the classic PSS: stable, washed out and gain-bounded by construction), or a washed
out state-space block of a chosen order. The objective is the smallest margin of the engineer's
specification (``validation.modes``; :mod:`.targeted`) over every vertex (the fixed-order
idea of HIFOO, Burke et al. 2006), maximised by L-BFGS-B (scipy) on a soft minimum of the
margins from every start, then the bundle SQP of :mod:`.nonsmooth` on the exact minimum from
the best ends (Curtis, Mitchell & Overton 2017), or by the bundle SQP alone, from a start per
block built from modal residues (Pagola, Perez-Arriaga & Verghese 1989; Rogers 2000, ch. 7) and
optional seeded perturbations of it.

The result is judged by :func:`tcscframe.analysis.targets.check_specification` at every
vertex (exact eigenvalues): a controller that meets it is returned and reported as meeting the
specification at N models, with no LMI certificate (none is attempted: the closed loops of a
grid have hundreds of states and the specification is not one LMI region); one that does not
is no design (status ``infeasible``, the modes that fail in the message). Without
``validation.modes`` every oscillatory mode is a target at ``synthesis.specification``'s
damping (the one-region specification, by eigenvalues).
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np
from pydantic import Field, model_validator
from threadpoolctl import threadpool_limits

from tcscframe.analysis.targets import (EngineerSpecification, ModeSelector, ModeTarget,
                                        check_specification)
from tcscframe.errors import ModelError
from tcscframe.interfaces import StrictParameters, Synthesiser
from tcscframe.lti.loops import closed_loop
from tcscframe.lti.polytope import check_design_models
from tcscframe.types import DesignResult, LinearModel, Specification

from .common import make_controller
from .nonsmooth import Options, Region, maximise_min_damping
from .residues import modal_residues
from .structure import Block, LeadLagForm, StateSpaceForm, Structure
from .targeted import SpecificationProblem, smooth_merit


class BlockParameters(StrictParameters):
    """One block's form (YAML ``synthesis.parameters.block`` or a device's ``block``)."""

    form: Literal["lead-lag", "state-space"] = Field(
        "lead-lag", description="washout + gain + lead-lag stages, or a washed-out "
        "state-space block")
    stages: int = Field(2, ge=1, le=4, description="lead-lag stages (form lead-lag): order "
                        "1 + stages")
    order: int = Field(4, ge=2, le=12, description="states of a state-space block, its "
                       "washouts (one per input) included")
    washout_time_constant_s: float = Field(10.0, gt=0, description="Tw, s")
    max_peak_gain: float = Field(50.0, gt=0, description="bound on the block's gain at every "
                                 "frequency (lead-lag form, by construction), output units "
                                 "per input unit")
    max_stage_ratio: float = Field(20.0, gt=1, description="T1/T2 of each stage lies in "
                                   "[1/r, r]")
    time_constant_range_s: tuple[float, float] = Field(
        (0.02, 2.0), description="range of each stage's pole time constant T2, s (its zero's "
        "T1 = ratio x T2 lies in [T2/r, r T2], r = max_stage_ratio)")

    @model_validator(mode="after")
    def _range(self):
        lo, hi = self.time_constant_range_s
        if not 0 < lo < hi:
            raise ValueError("time_constant_range_s must be (low, high) with 0 < low < high")
        return self

    def form_object(self):
        if self.form == "lead-lag":
            return LeadLagForm(self.stages, self.washout_time_constant_s, self.max_peak_gain,
                               self.max_stage_ratio, tuple(self.time_constant_range_s))
        return StateSpaceForm(self.order, self.washout_time_constant_s)


class DeviceParameters(StrictParameters):
    """One device: the plant output it measures, the plant input it drives."""

    input: str | None = Field(None, description="plant output the device's controller reads "
                              "(e.g. G9.omega; default: the plant's only output)")
    output: str | None = Field(None, description="plant input it drives (e.g. G9.Vref; "
                               "default: the plant's only input)")
    block: BlockParameters | None = Field(None, description="this device's block (default: "
                                          "the synthesiser's block)")


class CoordinatedParameters(StrictParameters):
    """Options of ``coordinated``."""

    structure: Literal["decentralised", "wide-area"] = Field(
        "decentralised", description="one block per device from its own signal, or one MIMO "
        "block from every device's signal to every device's input")
    devices: list[DeviceParameters] = Field(min_length=1, description="the devices, each "
                                            "with its signal")
    block: BlockParameters = Field(default_factory=BlockParameters,
                                   description="the form of every block (wide-area: of the "
                                   "one block, which must be state-space)")
    method: Literal["quasi-newton", "bundle"] = Field(
        "quasi-newton", description="L-BFGS on a soft minimum of the margins (scipy), or the "
        "bundle SQP on their exact minimum (fixed-order's optimiser)")
    polish_iterations: int = Field(80, ge=0, description="bundle SQP iterations on the exact "
                                   "minimum after the quasi-Newton runs, per polished start")
    refine_starts: int = Field(2, ge=1, description="the starts, best first by the merit "
                               "of their first quasi-Newton run, that go on at 5 x sharpness")
    polish_starts: int = Field(1, ge=1, description="of those, the starts (best first) that "
                               "the bundle SQP polishes")
    sharpness: float = Field(400.0, gt=0, description="beta of the soft minimum (per unit "
                             "of damping ratio)")
    random_starts: int = Field(0, ge=0, description="seeded random starts besides the "
                               "residue start")
    max_iterations: int = Field(80, gt=0, description="per start")
    wall_time_s: float = Field(60.0, gt=0, description="for all starts together")
    seed: int = 0
    gradient_samples: int = Field(1, ge=0, description="sampled points per iteration whose "
                                  "active gradients join the bundle")
    active_band: float = Field(0.01, gt=0, description="margins within this of the smallest "
                               "enter the bundle")
    penalty: float = Field(10.0, gt=0, description="exact-penalty weight of the pole region")
    min_decay_rate: float = Field(1e-3, gt=0, description="every closed-loop eigenvalue but "
                                  "the rigid-body modes at Re(s) <= -alpha, 1/s")
    start_damping_gain: float = Field(0.03, gt=0, description="the residue start's gain "
                                      "asks this much damping of each block's mode (first "
                                      "order)")
    qp_solver: Literal["piqp", "osqp", "clarabel"] = "piqp"

    @model_validator(mode="after")
    def _devices(self):
        outputs = [d.output for d in self.devices]
        if len(self.devices) > 1 and None in outputs + [d.input for d in self.devices]:
            raise ValueError("with several devices each names its input and output")
        if len(set(outputs)) != len(outputs):
            raise ValueError(f"two devices drive the same plant input: {outputs}")
        if self.structure == "wide-area" and self.block.form != "state-space":
            raise ValueError("a wide-area block reads several signals: its form must be "
                             "state-space")
        return self


class Coordinated(Synthesiser):
    """Several devices designed together for the engineer's specification."""

    name = "coordinated"
    Parameters = CoordinatedParameters
    summary = ("several devices designed together (decentralised or wide-area; lead-lag or "
               "state-space blocks) for the engineer's specification, by eigenvalue "
               "optimisation (bundle SQP)")
    takes_engineer_specification = True

    #: the conformance suite's designs must carry an LMI certificate; this synthesiser judges
    #: its controllers by exact eigenvalues against the engineer's specification instead
    known_failures = {"designs": "no LMI certificate by design: judged by "
                      "exact eigenvalues (tests/plugins/test_coordinated.py)"}

    @classmethod
    def conformance_examples(cls, workdir) -> list[dict]:
        # one device on the suite's single-input, single-output plants
        return [{"devices": [{}], "max_iterations": 40, "block": {"stages": 1}}]

    # -------------------------------------------------------------------------------------
    def structure(self, plant: LinearModel | None = None) -> Structure:
        """The controller's structure; a device without signal names takes ``plant``'s only
        output and input."""
        p = self.parameters

        def only(names, given, what):
            if given is not None:
                return given
            if plant is None or len(names) != 1:
                raise ModelError(f"{self.name}: name the device's {what}: the plant has "
                                 f"{what}s {list(names) if plant is not None else '?'}")
            return names[0]

        reads = [only(plant.output_names if plant else (), d.input, "output")
                 for d in p.devices]
        drives = [only(plant.input_names if plant else (), d.output, "input")
                  for d in p.devices]
        if p.structure == "wide-area":
            return Structure((Block(tuple(reads), tuple(drives), p.block.form_object()),))
        return Structure(tuple(Block((r,), (u,), (d.block or p.block).form_object())
                               for r, u, d in zip(reads, drives, p.devices)))

    @staticmethod
    def fallback_specification(specification: Specification) -> EngineerSpecification:
        """Every oscillatory mode a target at the region's damping (module docstring)."""
        return EngineerSpecification(
            (ModeTarget(ModeSelector(), specification.min_damping_ratio,
                        specification.min_decay_rate),), band_hz=(0.0, np.inf))

    def residue_start(self, structure: Structure, models, problem: SpecificationProblem):
        """A start per block from modal residues at the first vertex.

        A lead-lag block's first-order effect on judged mode ``m`` is ``d lambda_m = R_m K
        H(lambda_m)`` (positive feedback, :mod:`.residues`), a damping change of about
        ``-Re(R_m K H(lambda_m)) / omega_m``. Identical stages ``(T1, T2)`` and the sign of ``K``
        are chosen on a grid to maximise the smallest cosine between ``R_m H`` and the
        direction that damps (``-1``) over the modes this block is for (its residue at least
        half the largest of any device's and a tenth of its own largest), the targets below
        their bound first; the gain then
        asks ``start_damping_gain`` of the targets below their bound, to first order, within
        the peak-gain bound. State-space blocks start small and stable (their washout, then a
        free block with real poles around the oscillation scale)."""
        p = self.parameters
        model, judged = models[0], problem.judged[0]
        rng = np.random.default_rng(p.seed)
        residues = {i: self._residues(block, model, judged)
                    for i, block in enumerate(structure.blocks)
                    if isinstance(block.form, LeadLagForm)}
        best = np.max(np.abs(np.array(list(residues.values()))), axis=0) if residues else None
        parts = []
        for i, block in enumerate(structure.blocks):
            form = block.form
            if isinstance(form, StateSpaceForm):
                q = form.free_order(len(block.reads))
                scale = problem.region.rate_scale
                Af = -scale * np.diag(np.geomspace(0.5, 2.0, q))
                Bf = 1e-2 * rng.standard_normal((q, len(block.reads)))
                Cf = 1e-2 * rng.standard_normal((len(block.drives), q))
                parts.append(np.concatenate([Af.ravel(), Bf.ravel(), Cf.ravel()]))
                continue
            # the modes this block is (nearly) the best device for
            ours = np.abs(residues[i]) >= 0.5 * best
            parts.append(self._lead_lag_start(form, residues[i], ours, judged))
        return np.concatenate(parts)

    @staticmethod
    def _residues(block: Block, model, judged) -> np.ndarray:
        """Residues of the block's channel at each judged mode of ``model``."""
        found = modal_residues(model, model.input_names.index(block.drives[0]),
                               model.output_names.index(block.reads[0]))
        return np.array([found.residues[int(np.argmin(np.abs(found.eigenvalues - x)))]
                         for x in judged.eigenvalues], complex)

    @staticmethod
    def stable_start(structure: Structure, problem: SpecificationProblem, theta):
        """``theta`` with every lead-lag gain scaled by the power of two in ``1 .. 1/256``
        of the best merit: the first-order rule sees the oscillatory modes only, and a large
        gain can push a real mode of the loop across the axis."""
        best = (-np.inf, theta)
        for k in range(9):
            parts = []
            for block, part in zip(structure.blocks, structure.split(theta)):
                if isinstance(block.form, LeadLagForm):
                    gain, t1, t2 = block.form.values(part)
                    part = block.form.parameters_for(gain / 2 ** k, t1, t2)
                parts.append(part)
            scaled = np.concatenate(parts)
            merit = problem.evaluate(scaled).merit
            if merit > best[0]:
                best = (merit, scaled)
        return best[1]

    def _lead_lag_start(self, form: LeadLagForm, R: np.ndarray, ours: np.ndarray, judged):
        """The grid search of :meth:`residue_start` for one lead-lag block (residues ``R`` at
        the judged modes; ``ours``: the modes it is nearly the best device for)."""
        lam = judged.eigenvalues
        if not lam.size:
            return form.parameters_for(0.0, [1.0] * form.stages, [1.0] * form.stages)
        zeta = -lam.real / np.abs(lam)
        short = np.array([role == "target" and z < b for role, z, b in
                          zip(judged.roles, zeta, judged.bounds)])
        reached = (np.abs(R) >= 0.1 * np.max(np.abs(R))) & ours
        if not reached.any():  # the best device for no mode: its own best-reached modes
            reached = np.abs(R) >= 0.1 * np.max(np.abs(R))
        tw = form.washout_time_constant_s
        best = (-np.inf, None)
        lo, hi = form.time_constant_range_s
        for t2 in np.geomspace(lo, hi, 25):
            for ratio in np.geomspace(1 / form.max_stage_ratio, form.max_stage_ratio, 25):
                H = tw * lam / (1 + tw * lam) * ((1 + ratio * t2 * lam) / (1 + t2 * lam)) \
                    ** form.stages
                for sign in (1.0, -1.0):
                    shift = sign * R * H
                    cosine = -shift.real / np.maximum(np.abs(shift), 1e-300)
                    score = (np.min(cosine[reached & short]) if np.any(reached & short)
                             else -np.inf, np.min(cosine[reached]))
                    if best[1] is None or score > best[0]:
                        best = (score, (t2, ratio, sign, shift))
        t2, ratio, sign, shift = best[1]
        damping = -shift.real / np.abs(lam)   # first-order damping change per unit gain
        asked = np.where(short & (damping > 0), judged.bounds + self.parameters.start_damping_gain
                         - zeta, 0.0)
        gain = float(np.max(np.where(damping > 0, asked / np.maximum(damping, 1e-300), 0.0)))
        return form.parameters_for(sign * max(gain, 1e-6), [ratio * t2] * form.stages,
                                   [t2] * form.stages)

    # -------------------------------------------------------------------------------------
    def synthesise(self, uncertainty, specification: Specification, backend,
                   modes: EngineerSpecification | None = None) -> DesignResult:
        start = time.perf_counter()
        p = self.parameters
        models = tuple(uncertainty.vertices())
        check_design_models(models, self.name)
        structure = self.structure(models[0])
        for name in structure.inputs:
            if name not in models[0].output_names:
                raise ModelError(f"{self.name}: device signal {name!r} is not a plant output "
                                 f"(outputs: {list(models[0].output_names)})")
        for name in structure.outputs:
            if name not in models[0].input_names:
                raise ModelError(f"{self.name}: device input {name!r} is not a plant input "
                                 f"(inputs: {list(models[0].input_names)})")
        spec = modes if modes is not None else self.fallback_specification(specification)
        # the closed loops of a grid are eigenproblems of ~100 states: on one thread they are
        # several times faster than with a BLAS pool competing for the same cores
        with threadpool_limits(1):
            return self._design(models, structure, spec, specification, start)

    def _design(self, models, structure, spec, specification, start) -> DesignResult:
        p = self.parameters
        fastest = max(float(np.max(np.abs(m.poles()))) for m in models)
        poles = models[0].poles()
        oscillatory = poles[poles.imag > 1e-6]
        rate = float(np.min(oscillatory.imag)) if oscillatory.size else 1.0
        region = Region(p.min_decay_rate, 10 * fastest, 1e-3, rate)
        problem = SpecificationProblem(models, structure, spec, region, p.penalty)
        options = Options(max_iterations=p.max_iterations, wall_time_s=p.wall_time_s,
                          penalty=p.penalty, active_band=p.active_band,
                          gradient_samples=p.gradient_samples, qp_solver=p.qp_solver)
        starts = [("residue", self.stable_start(structure, problem,
                                                self.residue_start(structure, models, problem)))]
        rng = np.random.default_rng(p.seed)
        for i in range(p.random_starts):
            starts.append((f"random-{i}", starts[0][1] + 0.5 * rng.standard_normal(
                structure.size)))
        deadline = time.perf_counter() + p.wall_time_s
        runs, ends = [], []
        for i, (label, theta0) in enumerate(starts):
            counted = problem.evaluations
            initial = problem.evaluate(theta0)
            if p.method == "quasi-newton":
                theta, final, stop, iterations = self._quasi_newton(problem, theta0,
                                                                    p.sharpness, deadline)
                accepted = iterations
            else:
                theta, final, trace = maximise_min_damping(problem, theta0, options,
                                                           p.seed + i, deadline)
                stop, iterations, accepted = trace.stop, trace.iterations, trace.accepted
            runs.append({"start": label, "start_margin": initial.objective,
                         "start_violation": initial.violation,
                         "margin": final.objective, "violation": final.violation,
                         "iterations": iterations, "accepted_steps": accepted,
                         "stop": stop, "worst_model": final.worst_model,
                         "evaluations": problem.evaluations - counted})
            ends.append((i, theta, final))
        if p.method == "quasi-newton":
            ends = self._refine(problem, options, ends, runs, deadline)
        i, theta, final = max(ends, key=lambda end: end[2].merit)
        label = starts[i][0]
        Ac, Bc, Cc, Dc = structure.matrices(theta)
        controller = make_controller(Ac, Bc, Cc, Dc, models[0], structure.inputs,
                                     structure.outputs, self.name,
                                     metadata={"start": label, "structure": p.structure})
        check = check_specification(models, [closed_loop(m, controller) for m in models], spec)
        bounds = structure.peak_gain_bounds(theta)
        diagnostics = {
            "runs": runs, "chosen_start": label, "structure": p.structure,
            "blocks": [{"reads": list(b.reads), "drives": list(b.drives), "order": b.order,
                        "form": type(b.form).__name__} for b in structure.blocks],
            "parameters": self._physical(structure, theta),
            "peak_gain_bounds": bounds, "smallest_margin": final.objective,
            "evaluations": problem.evaluations,
            "region_violation": final.violation, "order": controller.order,
            "engineer_specification": check.as_dict(),
            "design_wall_time_s": time.perf_counter() - start,
            "deterministic": all("wall-time limit" not in r["stop"] for r in runs)}
        summary = (f"{self.name}: {p.structure}, {len(structure.blocks)} block(s), order "
                   f"{controller.order}, best of {len(starts)} start(s) from {label!r}: "
                   f"smallest specification margin {final.objective:+.4f} over "
                   f"{len(models)} vertices")
        # the verdict is the specification's own (every non-rigid closed-loop eigenvalue in
        # the open left half-plane), and a stable controller; the optimiser's decay-rate
        # margin min_decay_rate is a device of the search, not a requirement
        controller_stable = controller.order == 0 or \
            bool(np.all(np.linalg.eigvals(controller.A).real < 0))
        diagnostics["controller_stable"] = controller_stable
        if check.passed and controller_stable:
            return DesignResult(self.name, specification, controller, None, (), "feasible",
                                f"{summary}; meets the engineer's specification at "
                                f"{len(models)} models by exact eigenvalues; no LMI "
                                "certificate (none attempted)", diagnostics)
        failing = [v for v in check.verdicts if not v.passed]
        words = "; ".join(f"{v.point}: {v.role} {v.frequency_hz:.3f} Hz at "
                          f"{v.closed_loop_damping:.2%} (needs {v.required:.2%})"
                          for v in failing[:5])
        more = f" and {len(failing) - 5} more" if len(failing) > 5 else ""
        return DesignResult(self.name, specification, None, None, (), "infeasible",
                            f"{summary}; the best controller found misses the engineer's "
                            f"specification ({words}{more}): no controller", diagnostics)

    def _refine(self, problem: SpecificationProblem, options: Options, ends, runs, deadline):
        """The quasi-Newton ends refined, best first by merit (successive halving, Jamieson &
        Talwalkar 2016): the ``refine_starts`` best go on with L-BFGS at ``5 beta`` from
        where they stopped (the soft minimum lies up to ``log(N)/beta`` below the true one:
        the continuation keeps the first run's easy landscape and the second's accuracy);
        of those, the ``polish_starts`` best are polished by the bundle SQP on the exact
        minimum (its merit never falls). The other starts keep their ends: each sharper run
        and each polish costs about as many evaluations as the first run of a start."""
        p = self.parameters
        out = list(ends)

        def ranked(among):
            return sorted(among, key=lambda k: -out[k][2].merit)

        def record(k, counted, final, stop, iterations):
            runs[k].update(margin=final.objective, violation=final.violation,
                           iterations=runs[k]["iterations"] + iterations,
                           stop=f"{runs[k]['stop']}; {stop}", worst_model=final.worst_model,
                           evaluations=runs[k]["evaluations"] + problem.evaluations - counted)

        refined = ranked(range(len(out)))[:p.refine_starts]
        for k in refined:
            counted = problem.evaluations
            i, theta, _ = out[k]
            theta, final, stop, iterations = self._quasi_newton(problem, theta,
                                                                5 * p.sharpness, deadline)
            out[k] = (i, theta, final)
            record(k, counted, final, stop, iterations)
        if not p.polish_iterations:
            return out
        polish = Options(**{**options.__dict__, "max_iterations": p.polish_iterations})
        for k in ranked(refined)[:p.polish_starts]:
            counted = problem.evaluations
            i, theta, _ = out[k]
            theta, final, trace = maximise_min_damping(problem, theta, polish, p.seed + i,
                                                       deadline)
            out[k] = (i, theta, final)
            record(k, counted, final, f"bundle polish: {trace.stop}", trace.iterations)
        return out

    def _quasi_newton(self, problem: SpecificationProblem, theta0, sharpness: float,
                      deadline):
        """L-BFGS-B (scipy) on :func:`.targeted.smooth_merit` with the soft minimum's
        ``sharpness``, from ``theta0`` until ``max_iterations`` or the wall time; returns
        ``(theta, evaluation, stop, iterations)``: when the wall time stops it, the last
        completed iterate and the number of iterations completed (scipy's callback runs once
        after each)."""
        from scipy.optimize import minimize

        p = self.parameters
        best = {"theta": np.array(theta0, float), "iterations": 0}

        def fun(x):
            if time.perf_counter() > deadline:
                raise _OutOfTime
            return smooth_merit(problem, x, sharpness, p.penalty, p.active_band)

        def remember(x):
            best["theta"] = np.array(x, float)
            best["iterations"] += 1

        try:
            result = minimize(fun, best["theta"], jac=True, method="L-BFGS-B",
                              callback=remember, options={"maxiter": p.max_iterations})
            theta, stop, iterations = result.x, str(result.message), int(result.nit)
        except _OutOfTime:
            theta, stop, iterations = best["theta"], "wall-time limit", best["iterations"]
        return theta, problem.evaluate(theta), stop, iterations

    @staticmethod
    def _physical(structure: Structure, theta) -> list[dict]:
        """Each lead-lag block's gain and time constants (s), for the record."""
        out = []
        for block, part in zip(structure.blocks, structure.split(theta)):
            if isinstance(block.form, LeadLagForm):
                gain, t1, t2 = block.form.values(part)
                out.append({"drives": list(block.drives), "reads": list(block.reads),
                            "gain": float(gain),
                            "washout_time_constant_s": block.form.washout_time_constant_s,
                            "T1_s": [float(t) for t in t1], "T2_s": [float(t) for t in t2]})
        return out


class _OutOfTime(Exception):
    """The wall time ran out inside an L-BFGS iteration."""


__all__ = ["Coordinated", "CoordinatedParameters"]
