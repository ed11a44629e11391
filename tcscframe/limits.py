"""Bounded work: what a run may cost, announced and refused before the work starts.

An experiment's ``limits:`` section (every field optional; the defaults below) bounds the
expensive steps; ``tcscframe run`` or ``study --limit NAME=VALUE`` raises one for a single
run (every combination of a study)::

    limits:
      lmi_unknowns: 20000     # scalar unknowns of one LMI problem
    lmi_block_size: 500     # rows of the largest matrix inequality of one LMI problem
      map_points: 10000       # operating points of all robustness maps together
      simulation_steps: 1000000   # time steps of one nonlinear simulation
      max_wall_time: null     # s for the whole run, every stage (null: none)

Why these measures: an interior-point SDP solver forms and factors the Schur complement
matrix, one row and column per scalar unknown ``m`` — ``8 m^2`` bytes and about ``m^3/3``
flops per iteration (Vandenberghe & Boyd, "Semidefinite programming", SIAM Review 38(1), 1996,
sec. 7): 20 000 unknowns are a 3.2 GB matrix. Forming it costs about ``m^2 sum k^2 + m sum
k^3`` flops for blocks of ``k`` rows, so the block size bounds the work as much: the modal
certificate of a given controller of order 300 on a 4-state plant has only 738 unknowns but
blocks of 606 rows (5e11 flops, 75 s per iteration here), the 68-bus PST closed loop of 130
states blocks of 260. A robustness map costs one equilibrium, one linearisation and one
eigenvalue problem per point; a simulation at least one step per output sample (the simulator
says how many, :meth:`tcscframe.interfaces.Simulator.estimated_steps`).

A limit that would be exceeded is a :class:`WorkLimitError` (exit 2, one line) saying what the
step would cost, raised when the size is known and before the work is done: the map points and
simulation steps, known from the experiment file alone, already by ``validate`` (the same
message, at the line of ``maps`` or ``simulation.duration``: :func:`experiment_issues`), the LMI unknowns as the problem declares them (before its constraints
are even assembled). ``max_wall_time`` stops the run wherever it is (:mod:`tcscframe.deadline`).
"""

from __future__ import annotations

import contextlib
import contextvars
from typing import Mapping

from pydantic import Field

from .errors import TcscframeError
from .interfaces import StrictParameters


class Limits(StrictParameters):
    """The ``limits:`` section of an experiment (see the module docstring)."""

    lmi_unknowns: int = Field(20_000, ge=1, description="scalar unknowns of one LMI problem "
                              "(the Schur complement matrix of an interior-point solver has "
                              "8 m^2 bytes)")
    lmi_block_size: int = Field(500, ge=1, description="rows of the largest matrix "
                                "inequality of one LMI problem")
    map_points: int = Field(10_000, ge=1, description="operating points of all robustness "
                            "maps together")
    simulation_steps: int = Field(1_000_000, ge=1, description="time steps of one nonlinear "
                                  "simulation (integrator steps or output samples)")
    max_wall_time: float | None = Field(None, gt=0, description="s for the whole run, every "
                                        "stage; null: no limit")


class WorkLimitError(TcscframeError):
    """A step would cost more than the experiment's limits allow (nothing of it was done)."""

    exit_code = 2


_CURRENT: contextvars.ContextVar[Limits] = contextvars.ContextVar("tcscframe_limits",
                                                                   default=Limits())


def current() -> Limits:
    """The limits of the run in progress (the defaults outside a run)."""
    return _CURRENT.get()


@contextlib.contextmanager
def applied(limits: Limits):
    """Make ``limits`` the current ones for the block."""
    token = _CURRENT.set(limits)
    try:
        yield limits
    finally:
        _CURRENT.reset(token)


def _hint(name: str, value) -> str:
    return (f"(limits.{name}: {value}; raise it in the experiment's 'limits:' section or with "
            f"--limit {name}=N)")


def raised(limits: Limits, overrides: Mapping[str, str] | None) -> Limits:
    """``limits`` with the ``--limit NAME=VALUE`` overrides (validated like the section)."""
    if not overrides:
        return limits
    from pydantic import ValidationError

    from .errors import ConfigurationError

    try:
        return Limits.model_validate({**limits.model_dump(), **dict(overrides)})
    except ValidationError as exc:
        raise ConfigurationError([("--limit", None, ".".join(map(str, e["loc"])), e["msg"])
                                  for e in exc.errors()]) from None


def check_lmi_unknowns(problem: str, unknowns: int) -> None:
    """Refuse an LMI problem as soon as its declared unknowns exceed the limit."""
    limit = current().lmi_unknowns
    if unknowns > limit:
        gigabytes = 8.0 * unknowns ** 2 / 1e9
        raise WorkLimitError(
            f"the LMI problem {problem!r} has at least {unknowns} scalar unknowns: an "
            f"interior-point solver's Schur complement matrix alone would need "
            f"{gigabytes:.1f} GB and about {unknowns ** 3 / 3:.1e} flops per iteration; "
            f"refused before solving {_hint('lmi_unknowns', limit)}")


def check_lmi_blocks(problem: str, unknowns: int, block_sizes) -> None:
    """Refuse an assembled LMI problem whose largest block exceeds the limit, before it is
    solved, with the estimated cost of one interior-point iteration."""
    block_sizes = list(block_sizes)
    limit = current().lmi_block_size
    largest = max(block_sizes, default=0)
    if largest > limit:
        flops = unknowns ** 2 * sum(k * k for k in block_sizes) + \
            unknowns * sum(k ** 3 for k in block_sizes)
        raise WorkLimitError(
            f"the LMI problem {problem!r} has a {largest} x {largest} block ({len(block_sizes)} "
            f"blocks, {unknowns} unknowns): about {flops:.1e} flops per interior-point "
            f"iteration; refused before solving {_hint('lmi_block_size', limit)}")


def experiment_issues(experiment, limits: Limits) -> list[tuple[tuple, str]]:
    """The known sizes of ``experiment`` that exceed ``limits``, as ``(YAML path of the
    field, message)``: computed from the specification alone (a map's points from its axes,
    never expanding its grid; a simulation's steps from its duration and step settings), so
    that ``validate`` refuses them at their line and ``run`` before any work."""
    issues = []
    points = sum(a * b for a, b in (spec.shape for spec in experiment.maps))
    if points > limits.map_points:
        shapes = ", ".join(f"{spec.name!r} {spec.shape[0]} x {spec.shape[1]}"
                           for spec in experiment.maps)
        issues.append((("maps",), (
            f"the robustness maps ({shapes}) have {points} operating points, each an "
            f"equilibrium, a linearisation and an eigenvalue problem per loop; refused before "
            f"any work {_hint('map_points', limits.map_points)}")))
    simulation = experiment.simulation
    if simulation is not None:
        steps = _simulation_steps(simulation)
        if steps is not None and steps > limits.simulation_steps:
            issues.append((("simulation", "duration"), (
                f"a simulation of {simulation.duration:g} s with {simulation.name!r} takes at "
                f"least {steps} time steps (each a Newton solve of the network; its time "
                f"series {steps * 8 / 1e6:.0f} MB per recorded signal); refused before any "
                f"work {_hint('simulation_steps', limits.simulation_steps)}")))
    return issues


def check_experiment(experiment, limits: Limits) -> None:
    """Refuse, before any work, an experiment whose known sizes exceed ``limits``."""
    for _, message in experiment_issues(experiment, limits):
        raise WorkLimitError(message)


def _simulation_steps(simulation) -> int | None:
    from .registry import get_registry, validate_parameters

    try:
        cls = get_registry().get("simulator", simulation.name)
        return cls.estimated_steps(validate_parameters(cls, simulation.parameters),
                                   simulation.duration)
    except TcscframeError:  # reported where the section is validated
        return None
    except OverflowError:  # more steps than a float counts (1e308 s)
        return 2 ** 63


__all__ = ["Limits", "WorkLimitError", "applied", "check_experiment", "check_lmi_blocks",
           "experiment_issues",
           "check_lmi_unknowns",
           "current", "raised"]
