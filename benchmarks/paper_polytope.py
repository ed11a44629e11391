"""The paper's design polytope, read from the shipped case file so that every benchmark uses
exactly what ``tcscframe run cases/kundur-tcsc-2007.yaml`` designs on."""

from __future__ import annotations

from pathlib import Path

CASE = Path(__file__).resolve().parents[1] / "cases" / "kundur-tcsc-2007.yaml"


def paper_models():
    """The five 23-state design models, or ``None`` when the Kundur plant is not registered."""
    from tcscframe.pipeline import Pipeline
    from tcscframe.registry import get_registry
    from tcscframe.schema import load_experiment

    if "kundur-two-area" not in get_registry().names("plant"):
        return None
    return Pipeline(load_experiment(CASE)).design_models()
