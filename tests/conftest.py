"""Shared fixtures: a registry of the installed plugins, and small helpers."""

from __future__ import annotations

import os

# Before numpy is imported (see tcscframe/__init__.py for why).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import signal
import textwrap
from pathlib import Path

import pytest

from tcscframe.registry import get_registry
from tcscframe.testing import InaccurateBackend  # noqa: F401 - shared by the tests

REPO = Path(__file__).resolve().parents[1]

# A suite started in the background by a non-interactive shell (`cmd &`, nohup, some CI
# runners) inherits SIGINT ignored (POSIX: asynchronous commands without job control), and so
# does every process it starts; the Ctrl-C tests need it delivered. Python's own handler here:
# forked workers inherit it, executed children get the default action.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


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
