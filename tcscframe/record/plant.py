"""The modes of a model and the design plant's operating points and uncertainty set."""

from __future__ import annotations

from typing import Any, Optional

from .base import Number, PluginObject, RecordModel, absent, field


class Mode(RecordModel):
    """One oscillatory mode (one eigenvalue of each conjugate pair, ``imag > 0``)."""

    real: float = field("real part of the eigenvalue, 1/s")
    imag: float = field("imaginary part of the eigenvalue, rad/s")
    frequency_hz: float = field("frequency, Hz (imag / 2 pi)")
    damping_ratio: float = field("damping ratio -real/|lambda|, a fraction (0.05 = 5 %)")
    kind: str = field("inter-area, local-<area>, or oscillatory (a plant without speed "
                      "states)")
    speed_participation: Number = field("share of the mode's participation held by the "
                                        "speed states, 0-1 (null without speed states)", None)
    dominant: list[tuple[str, float]] = field("the most participating states and their "
                                              "participation factors, largest first", [])
    speed_shape: dict[str, tuple[float, float]] = field(
        "speed mode shape per speed state: (magnitude normalised to 1, angle in degrees)", {})


class Loop(RecordModel):
    """The modes of one model (open loop) at one operating point or vertex."""

    modes: list[Mode] = field("the oscillatory modes")
    min_damping_ratio: Number = field("minimum damping ratio over every mode of the model "
                                      "(not only the listed ones) but its rigid-body modes, "
                                      "a fraction")


class ClosedLoop(Loop):
    """The closed loop of one controller with the validation model at one operating point."""

    in_region: bool = field("every closed-loop pole is in the specification's region")


# ------------------------------------------------------------------- plant and uncertainty ----
class DesignModel(RecordModel):
    """The design plant's linear model (the same signals at every operating point)."""

    n_states: int = field("number of states")
    state_names: list[str] = field("state names")
    inputs: list[str] = field("input names")
    outputs: list[str] = field("output names")


class OperatingPointRecord(RecordModel):
    """One design operating point: what defines it, its equilibrium and open-loop modes."""

    parameters: PluginObject = field("the operating point's parameters (the plant's)")
    equilibrium: PluginObject = field("the plant's diagnostics of the equilibrium "
                                      "(power flow, setpoints; units in the plant's names)")
    summary: dict[str, Number] = field("the plant's summary quantities, 'label (unit)': "
                                       "value", {})
    open_loop: Loop = field("open-loop modes of the design model")


class UncertaintyRecord(RecordModel):
    """The uncertainty set the design used."""

    name: str = field("the uncertainty-set plugin")
    vertices: list[str] = field("vertex names")
    n_states: int = field("states of every vertex")
    open_loop_min_damping_ratio: dict[str, Number] = field(
        "minimum open-loop damping ratio per vertex (rigid-body modes left out), a fraction")
    rigid_body_removed: Optional[list[Any]] = absent(
        "the rigid-body / reference modes taken out of the design model")
    open_loop: Optional[dict[str, Loop]] = absent(
        "modes of each vertex (runs without a plant: models from files or generated)")
