"""The conformance suite for every registered solver backend: the checks shipped in
:mod:`tcscframe.testing.backend_checks`, so that a third-party plugin runs exactly these
(``pytest --pyargs tcscframe.testing``). Backends not installed here are skipped, saying which
module they need."""

from tcscframe.testing import parametrize_with_checks, run_check


@parametrize_with_checks(kinds=["solver backend"])
def test_solver_backends_conform(kind, name, check, tmp_path):
    run_check(kind, name, check, tmp_path)
