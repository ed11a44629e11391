"""Figures of results as matplotlib :class:`~matplotlib.figure.Figure` objects, for notebooks
and for the report (which only saves them, :mod:`tcscframe.report.figures`).

Drawn with matplotlib's object API on an Agg canvas: no pyplot state, no window, safe in
worker processes; Jupyter shows a returned ``Figure`` as it shows any other, and
``figure.savefig(path)`` writes it.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ..types import LinearModel, SimulationResult, VerificationResult

#: Damping ratios and frequencies (Hz) of the grid lines on eigenvalue maps.
DAMPING_GRID = (0.05, 0.1, 0.2, 0.3)
FREQUENCY_GRID_HZ = 0.5
#: The band of electromechanical (local and inter-area) modes, Hz.
ELECTROMECHANICAL_BAND_HZ = (0.1, 2.0)


def new_figure(width: float, height: float, **options):
    """A :class:`~matplotlib.figure.Figure` on its own Agg canvas (no pyplot)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height), **options)
    FigureCanvasAgg(figure)
    return figure


def _fixed_margins(figure, left: float = 0.95, right: float = 0.2, bottom: float = 0.55,
                  top: float = 0.4, hspace: float = 0.45) -> None:
    """Place the axes of ``figure`` with margins given in inches (room for the tick labels, one
    axis label and a title): the layout :meth:`~matplotlib.figure.Figure.tight_layout` finds
    for these figures, without the extra rendering pass it needs to measure every text (about
    a quarter of a figure's drawing time). ``hspace``: gap between stacked axes, in inches."""
    width, height = figure.get_size_inches()
    rows = max(len(figure.axes), 1)
    usable = height - bottom - top
    figure.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height,
                           top=1 - top / height,
                           hspace=hspace * rows / max(usable - hspace * (rows - 1), 1e-3))


def _decade_grid(axis, frequency) -> None:
    """Plain decade labels (``0.01``, ``1``, ``100`` Hz) and the minor grid (2-9 times each
    decade) of a logarithmic frequency axis, shared by the axes stacked above it. Drawn as one
    collection of lines per axes instead of matplotlib's minor ticks: on a six-decade Bode
    plot the ~100 minor tick objects and the mathtext of its default ``10^k`` labels took half
    of the figure's drawing time."""
    from matplotlib.ticker import FuncFormatter, NullLocator

    frequency = np.asarray(frequency, float)
    positive = frequency[frequency > 0]
    if positive.size == 0:
        return
    axis.xaxis.set_major_formatter(FuncFormatter(lambda value, _position: f"{value:g}"))
    axis.xaxis.set_minor_locator(NullLocator())
    decades = np.arange(np.floor(np.log10(positive.min())), np.ceil(np.log10(positive.max())))
    minor = (10.0 ** decades[:, None] * np.arange(2, 10)[None, :]).ravel()
    minor = minor[(minor > positive.min()) & (minor < positive.max())]
    for shared in axis.get_shared_x_axes().get_siblings(axis):
        shared.vlines(minor, 0, 1, transform=shared.get_xaxis_transform(), colors="0.5",
                      linewidth=0.5, alpha=0.3, zorder=0.5)


def _legend_margin(labels, fontsize_in: float = 0.08) -> float:
    """Inches right of the axes for a legend of ``labels`` placed beside them: the marker,
    padding and the longest label at about 0.55 em a character (``x-small`` text), so that the
    layout needs no measuring pass (:func:`_fixed_margins`)."""
    longest = max((len(str(label)) for label in labels), default=0)
    return 0.55 + 0.55 * fontsize_in * longest


def _eigenvalues(item) -> np.ndarray:
    if isinstance(item, LinearModel):
        return item.poles()
    return np.asarray(item, complex).ravel()


def _eigenvalue_sets(items) -> tuple[dict, float | None]:
    """``{label: eigenvalues or model}`` and the specification's damping ratio, if any."""
    if isinstance(items, VerificationResult):
        return ({p.name: p.eigenvalues for p in items.points},
                items.specification.min_damping_ratio)
    if isinstance(items, LinearModel):
        return {items.name or "model": items}, None
    if isinstance(items, Mapping):
        return dict(items), None
    return {f"model {k + 1}": item for k, item in enumerate(items)}, None


def plot_eigenvalues(items, min_damping_ratio: float | None = None, title: str = "",
                     real_range: tuple[float, float] | None = None,
                     imag_range: tuple[float, float] | None = None,
                     annotations: Mapping[str, complex] | None = None):
    """Eigenvalues on the complex plane with the ``zeta = zeta_0`` line, as Fig. 5 of
    Kuiava, Ramos & Bretas (2007): real part (1/s) against imaginary part (rad/s, frequency in
    Hz on the right axis), upper half plane only, one marker per model.

    Parameters
    ----------
    items : LinearModel, VerificationResult, mapping label -> LinearModel or eigenvalues, or
        a sequence of those
        A verification result draws its closed-loop eigenvalues at every checked point, with
        its specification's damping line.
    min_damping_ratio : float, optional
        zeta_0 of the dashed line (default: the verification's, else 5 %).
    title : str
    real_range, imag_range : (low, high), optional
        Axis limits (1/s, rad/s); by default every eigenvalue with ``Im >= 0`` is shown.
    annotations : mapping label -> complex, optional
        Text placed next to points of the plane.

    Returns
    -------
    matplotlib.figure.Figure
    """
    sets, own = _eigenvalue_sets(items)
    zeta0 = min_damping_ratio if min_damping_ratio is not None else (
        own if own is not None else 0.05)
    if not 0.0 <= zeta0 < 1.0:
        raise ValueError("min_damping_ratio must lie in [0, 1)")
    figure = new_figure(8.5, 5)
    axes = figure.subplots()
    markers = "o^sDvP*Xh<>"
    top = 1.0
    for k, (name, item) in enumerate(sets.items()):
        eigs = _eigenvalues(item)
        eigs = eigs[eigs.imag >= 0]
        if imag_range is not None:
            eigs = eigs[(eigs.imag >= imag_range[0]) & (eigs.imag <= imag_range[1])]
        if real_range is not None:
            eigs = eigs[(eigs.real >= real_range[0]) & (eigs.real <= real_range[1])]
        axes.plot(eigs.real, eigs.imag, markers[k % len(markers)], fillstyle="none",
                  label=str(name))
        if eigs.size:
            top = max(top, eigs.imag.max())
    top = imag_range[1] if imag_range is not None else top * 1.05
    for zeta in DAMPING_GRID:  # constant-damping rays, labelled at the top
        if abs(zeta - zeta0) < 1e-12:
            continue
        run = zeta / np.sqrt(1.0 - zeta ** 2) * top
        axes.plot([0.0, -run], [0.0, top], color="0.8", linewidth=0.7, zorder=0)
        if real_range is None or -run >= real_range[0]:
            axes.annotate(f"{zeta:.0%}", (-run, top), fontsize="x-small", color="0.5",
                          ha="center", va="bottom", annotation_clip=False)
    for f_hz in np.arange(FREQUENCY_GRID_HZ, top / (2 * np.pi), FREQUENCY_GRID_HZ):
        axes.axhline(2 * np.pi * f_hz, color="0.85", linewidth=0.7, zorder=0)
    slope = zeta0 / np.sqrt(1.0 - zeta0 ** 2)
    axes.plot([0.0, -slope * top], [0.0, top], "k--", label=f"damping ratio {zeta0:.0%}")
    axes.axvline(0.0, color="0.6", linewidth=0.8)
    for label, point in (annotations or {}).items():
        point = complex(point)
        axes.annotate(label, (point.real, point.imag), textcoords="offset points",
                      xytext=(8, 8), fontsize="small")
    if real_range is not None:
        axes.set_xlim(*real_range)
    if imag_range is not None:
        axes.set_ylim(*imag_range)
    axes.set_xlabel("real part (1/s)")
    axes.set_ylabel("imaginary part (rad/s)")
    hertz = axes.secondary_yaxis("right", functions=(lambda w: w / (2 * np.pi),
                                                     lambda f: f * 2 * np.pi))
    hertz.set_ylabel("frequency (Hz)")
    axes.set_title(title)
    axes.grid(True, alpha=0.3)
    # beside the plane, not over the modes; room for it (and the Hz axis) set without
    # tight_layout's measuring pass over every text
    legend_width = _legend_margin([*sets, f"damping ratio {zeta0:.0%}"])
    axes.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.14, 1.0))
    width = figure.get_size_inches()[0]
    left = 0.65
    axes_width = (width - left - legend_width - 0.1) / 1.14
    _fixed_margins(figure, left=left, right=width - left - axes_width,
                   top=0.4 if title else 0.2)
    return figure


def plot_bode(full: LinearModel, others: Mapping[str, LinearModel] | None = None,
              frequencies_hz=None, title: str = "", band_hz=ELECTROMECHANICAL_BAND_HZ):
    """Magnitude (dB) and phase (deg) against frequency (Hz) of a controller and of others
    beside it (the reduced ones: the paper's Fig. 6), every channel of a MIMO one.

    Parameters
    ----------
    full : LinearModel
    others : mapping label -> LinearModel, optional
        Same inputs and outputs as ``full``.
    frequencies_hz : array_like, optional
        Default 1 mHz to 1 kHz (:data:`tcscframe.report.figures.DEFAULT_FREQUENCIES_HZ`).
    title : str
    band_hz : (low, high) or None
        Band shaded on both axes (the electromechanical modes by default).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .figures import frequency_response_comparison

    figure = new_figure(7.0, 6.0)
    ax_mag, ax_phase = figure.subplots(2, 1, sharex=True)
    data = {label: frequency_response_comparison(full, model, frequencies_hz)
            for label, model in (others or {}).items()}
    first = next(iter(data.values())) if data else frequency_response_comparison(
        full, full, frequencies_hz)
    frequency = first["frequency_hz"]
    channels = [(i, j) for i in range(full.n_outputs) for j in range(full.n_inputs)]

    def channel_label(base, i, j):
        if len(channels) == 1:
            return base
        return f"{base} [{full.output_names[i]} <- {full.input_names[j]}]"

    for i, j in channels:
        label = channel_label(f"full (order {full.n_states})", i, j)
        ax_mag.semilogx(frequency, first["magnitude_db_full"][:, i, j], "k-", lw=2, label=label)
        ax_phase.semilogx(frequency, first["phase_deg_full"][:, i, j], "k-", lw=2)
        for (name, values), style in zip(data.items(), ["--", "-.", ":", (0, (5, 1))] * 4):
            ax_mag.semilogx(frequency, values["magnitude_db_reduced"][:, i, j], linestyle=style,
                            label=channel_label(name, i, j))
            ax_phase.semilogx(frequency, values["phase_deg_reduced"][:, i, j], linestyle=style)
    if band_hz is not None:
        for axis in (ax_mag, ax_phase):
            axis.axvspan(*band_hz, color="0.9", zorder=0)
    ax_mag.set_ylabel("magnitude (dB)")
    ax_phase.set_ylabel("phase (deg)")
    ax_phase.set_xlabel("frequency (Hz)")
    ax_mag.legend(fontsize="small")
    for axis in (ax_mag, ax_phase):
        axis.grid(True, which="major", alpha=0.3)
    _decade_grid(ax_phase, frequency)
    if title:
        ax_mag.set_title(title)
    _fixed_margins(figure, top=0.4 if title else 0.2, hspace=0.25)
    return figure


def plot_simulation(runs: SimulationResult | Mapping[str, SimulationResult],
                    signals: Sequence[str] | str | None = None,
                    units: Mapping[str, str] | None = None):
    """Time responses (one panel per signal, one line per run) of nonlinear simulations.

    Parameters
    ----------
    runs : SimulationResult or mapping label -> SimulationResult
    signals : str or sequence of str, optional
        Outputs, states or inputs to draw (default every output of the first run).
    units : mapping signal -> unit, optional
        For the axis labels (a plant's ``LinearModel.metadata["units"]``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if isinstance(runs, SimulationResult):
        runs = {"response": runs}
    first = next(iter(runs.values()))
    if isinstance(signals, str):
        signals = [signals]
    signals = list(signals) if signals else list(first.output_names)
    units = dict(units or {})
    figure = new_figure(7.0, 0.4 + 2.8 * len(signals))
    axes = figure.subplots(len(signals), 1, sharex=True, squeeze=False)[:, 0]
    for axis, signal in zip(axes, signals):
        for label, run in runs.items():
            try:
                axis.plot(run.t, run.signal(signal), label=label)
            except KeyError:
                continue
        axis.set_ylabel(f"{signal} ({units.get(signal, 'in the plant units')})")
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=8)
    axes[-1].set_xlabel("time (s)")
    _fixed_margins(figure, top=0.2, hspace=0.25)
    return figure


def plot_damping_map(record, name: str | None = None):
    """Heat maps of the minimum damping ratio (%) over a robustness map's grid, one panel
    per loop, the design vertices marked and the specification's contour drawn.

    Parameters
    ----------
    record : RobustnessMap or RunRecord
        One map's record (:class:`tcscframe.record.RobustnessMap`, ``result.json`` -> ``maps``
        -> name), or the whole record of a run with ``name`` (default its first map); either
        may be given as its JSON object (it is validated).
    name : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.colors

    from ..record import RobustnessMap, RunRecord

    if isinstance(record, Mapping):
        record = (RunRecord if "maps" in record else RobustnessMap).model_validate(record)
    if isinstance(record, RunRecord):
        maps = record.maps or {}
        record = maps[name if name is not None else next(iter(maps))]
    labels = list(record.min_damping_ratio)
    x, y = (np.asarray(a.values) for a in record.axes)
    data = {k: 100 * np.asarray(record.min_damping_ratio[k], float) for k in labels}
    finite = np.concatenate([d[np.isfinite(d)] for d in data.values()] + [np.zeros(1)])
    vmin, vmax = float(np.min(finite)), float(np.max(finite))
    zeta0 = 100 * record.specification_min_damping_ratio
    figure = new_figure(4.2 * len(labels), 3.8, layout="constrained")
    axes = figure.subplots(1, len(labels), squeeze=False)
    for ax, label in zip(axes[0], labels):
        # the colour changes from red to green at the specification: green meets it
        norm = (matplotlib.colors.TwoSlopeNorm(zeta0, vmin, vmax) if vmin < zeta0 < vmax
                else matplotlib.colors.Normalize(vmin, vmax))
        mesh = ax.pcolormesh(x, y, data[label].T, shading="nearest", cmap="RdYlGn", norm=norm)
        if len(x) > 1 and len(y) > 1 and np.nanmin(data[label]) < zeta0 < np.nanmax(data[label]):
            contour = ax.contour(x, y, data[label].T, levels=[zeta0], colors="k",
                                 linewidths=1.2)
            ax.clabel(contour, fmt=lambda level: f"{level:g} %", fontsize=8)
        for vertex in record.vertices:
            ax.plot(*vertex.coordinates, marker="x", color="k", markersize=7)
        ax.set_title(label, fontsize=10)
        ax.set_xlabel(record.axes[0].name)
        ax.set_ylabel(record.axes[1].name)
    figure.colorbar(mesh, ax=axes[0].tolist(), label="minimum damping ratio (%)")
    figure.suptitle(f"Robustness map {record.name!r} ({record.n_points} operating "
                    "points; x: design vertices, line: specification)", fontsize=10)
    return figure


def plot_siting(record):
    """Heat map of the worst-case joint measure (geometric controllability x observability,
    log scale) of every candidate site (rows) for every target mode (columns), the proposed
    sites marked (docs/siting.md).

    Parameters
    ----------
    record : Siting or RunRecord
        The siting record (:class:`tcscframe.record.Siting`, ``result.json`` -> ``siting``),
        or the whole record of a run; either may be given as its JSON object (it is
        validated).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..record import RunRecord, Siting

    if isinstance(record, Mapping):
        record = (RunRecord if "siting" in record else Siting).model_validate(record)
    if isinstance(record, RunRecord):
        record = record.siting
    modes = [m.label for m in record.modes]
    sites = list(dict.fromkeys((m.input, m.output) for m in record.measures))
    joint = np.full((len(sites), len(modes)), np.nan)
    for m in record.measures:
        joint[sites.index((m.input, m.output)), modes.index(m.mode)] = (
            np.nan if m.joint is None else m.joint)
    logged = np.log10(np.maximum(joint, 1e-16))
    proposed = {(p.input, p.output) for p in record.proposed}
    figure = new_figure(max(5.0, 2.6 + 1.3 * len(modes)), max(2.8, 1.6 + 0.28 * len(sites)),
                        layout="constrained")
    ax = figure.subplots()
    mesh = ax.imshow(logged, aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(modes)), modes, rotation=30, ha="right", fontsize=8)
    ax.set_yticks(range(len(sites)), [f"{'* ' if s in proposed else ''}{s[0]} <- {s[1]}"
                                      for s in sites], fontsize=8)
    figure.colorbar(mesh, ax=ax, label="log10 joint measure (worst case)")
    ax.set_title("Siting: worst-case joint measure (* proposed)", fontsize=10)
    return figure


__all__ = ["plot_bode", "plot_damping_map", "plot_eigenvalues", "plot_simulation",
           "plot_siting"]
