"""Shared fixtures: a registry of the installed plugins, and small helpers."""

from __future__ import annotations

import os

# Before numpy is imported (see tcscframe/__init__.py for why).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import textwrap
from pathlib import Path

import pytest

from tcscframe.registry import get_registry
from tcscframe.testing import InaccurateBackend  # noqa: F401 - shared by the tests

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def registry():
    return get_registry()


@pytest.fixture
def write_yaml(tmp_path):
    """Write a dedented YAML text to a file and return its path."""

    def write(text: str, name: str = "experiment.yaml") -> Path:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text).lstrip("\n"), encoding="utf-8")
        return path

    return write
