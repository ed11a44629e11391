"""``dstab-lmi-sequential``: a decentralised (block-diagonal) controller, one device at a time
through the targeted LMI route, the whole loop certified at the end.

Device ``k`` (its own actuators and signals) is designed by the targeted route
(:class:`~tcscframe_dstab.targeted.TargetedDStabilityLmi`) for its own targets on the loop
already closed with devices ``1..k-1`` (plant plus their controllers, restricted to device
``k``'s input and output). Its controller has the order of its target subspace, not of the
loop. The controllers are stacked into one block-diagonal controller (each block reads only
its device's signals and drives only its actuators), and that controller's closed loop with
every full-order vertex is judged once more against the overall specification: the floor
certificate on the polytope and every mode by exact eigenvalues. The final verdict is about the
loop actually closed, so what a later device did to an earlier one's modes cannot go unseen.
Why this is sound and what the certificate proves: ``docs/lmi-synthesis.md`` §9.1.
"""

from __future__ import annotations

import time

import numpy as np
from pydantic import Field, model_validator

from tcscframe.interfaces import StrictParameters
from tcscframe.lti.loops import closed_loop
from tcscframe.lti.polytope import check_design_models
from tcscframe.schema import ModesSpec
from tcscframe.types import DesignResult, DesignStatus, LinearModel, Specification

from .targeted import TargetedDStabilityLmi, TargetedParameters


class DeviceSpec(StrictParameters):
    """One device: the plant inputs it drives, the plant outputs it reads, its own targets."""

    inputs: list[str] = Field(min_length=1, description="plant inputs (actuators)")
    outputs: list[str] = Field(min_length=1, description="plant outputs (its own signals)")
    modes: ModesSpec = Field(description="the modes this device is designed for, judged on "
                             "the loop it is closed on")


class SequentialParameters(TargetedParameters):
    """``dstab-lmi-targeted``'s options (``modes``: the overall specification, judged on the
    final loop) plus the devices, designed in the order given."""

    devices: list[DeviceSpec] = Field(min_length=1)

    @model_validator(mode="after")
    def _disjoint(self):
        for what in ("inputs", "outputs"):
            names = [n for d in self.devices for n in getattr(d, what)]
            shared = sorted({n for n in names if names.count(n) > 1})
            if shared:
                raise ValueError(f"devices share {what} {shared}: a decentralised controller "
                                 "gives each device its own")
        return self


def _channels(model: LinearModel, inputs, outputs, what: str) -> LinearModel:
    """``model`` restricted to the named inputs and outputs."""
    missing = [n for n in inputs if n not in model.input_names] + \
        [n for n in outputs if n not in model.output_names]
    if missing:
        from tcscframe.errors import ModelError

        raise ModelError(f"{what}: {missing} not among the plant's inputs "
                         f"{list(model.input_names)} and outputs {list(model.output_names)}")
    iu = [model.input_names.index(n) for n in inputs]
    iy = [model.output_names.index(n) for n in outputs]
    return LinearModel(model.A, model.B[:, iu], model.C[iy], model.D[np.ix_(iy, iu)],
                       state_names=model.state_names, input_names=tuple(inputs),
                       output_names=tuple(outputs), name=model.name, metadata=model.metadata)


def block_diagonal(blocks, name: str) -> LinearModel:
    """One controller from device controllers: ``Ac = diag(A_k)``, ``Bc = diag(B_k)``,
    ``Cc = diag(C_k)``, ``Dc = diag(D_k)``; states ``d<k>.<state>``."""
    from scipy.linalg import block_diag

    return LinearModel(block_diag(*[b.A for b in blocks]), block_diag(*[b.B for b in blocks]),
                       block_diag(*[b.C for b in blocks]), block_diag(*[b.D for b in blocks]),
                       state_names=tuple(f"d{k + 1}.{s}" for k, b in enumerate(blocks)
                                         for s in b.state_names),
                       input_names=tuple(n for b in blocks for n in b.input_names),
                       output_names=tuple(n for b in blocks for n in b.output_names),
                       name=name, metadata={"devices": [
                           {"inputs": list(b.input_names), "outputs": list(b.output_names),
                            "order": b.order} for b in blocks]})


class SequentialDStabilityLmi(TargetedDStabilityLmi):
    """Decentralised design device by device through the targeted LMI route; the
    block-diagonal controller judged on the full loop (module docstring)."""

    name = "dstab-lmi-sequential"
    Parameters = SequentialParameters
    summary = ("decentralised (block-diagonal) design, one device at a time through the "
               "targeted LMI route; the whole loop certified at the end")

    # the devices name their signals; the conformance check's impossible polytope names them
    # u0/y0 (the others u/y), so the example cannot name both: a ModelError says which names
    # are missing. The impossible design itself is tested in tests/core/test_targeted_lmi.py.
    known_failures = {"impossible": "the devices name the plant's signals (u, y); the "
                                    "impossible polytope's are u0, y0: a ModelError says so"}

    @classmethod
    def conformance_examples(cls, workdir) -> list[dict]:
        modes = {"targets": [{"band_hz": [0.1, 1.0], "min_damping_ratio": 0.1}]}
        return [{"modes": modes, "devices": [{"inputs": ["u"], "outputs": ["y"],
                                              "modes": modes}]}]

    def synthesise(self, uncertainty, specification: Specification, backend) -> DesignResult:
        start = time.perf_counter()
        p = self.parameters
        models = tuple(uncertainty.vertices())
        check_design_models(models, self.name)
        blocks, stages, steps = [], [], []
        for k, device in enumerate(p.devices, start=1):
            loops = [m if not blocks else closed_loop(m, block_diagonal(blocks, "so far"))
                     for m in models]
            sub = tuple(_channels(m, device.inputs, device.outputs, f"device {k}")
                        for m in loops)
            controller, failure, step_stages, diagnostics = self.design_on_targets(
                sub, device.modes.build(), specification, backend)
            steps.append({"device": k, "inputs": device.inputs, "outputs": device.outputs,
                          **diagnostics})
            stages.extend(step_stages)
            if controller is None:
                return DesignResult(self.name, specification, None, failure.certificate,
                                    tuple(stages), failure.status,
                                    f"device {k} ({', '.join(device.outputs)} -> "
                                    f"{', '.join(device.inputs)}): {failure.message}",
                                    {"route": "sequential", "devices": steps,
                                     "wall_time_s": time.perf_counter() - start})
            blocks.append(controller)
        controller = block_diagonal(blocks, self.name)
        return self.judge(models, controller, p.modes.build(), specification, backend,
                          tuple(stages), {"route": "sequential", "devices": steps}, start)
