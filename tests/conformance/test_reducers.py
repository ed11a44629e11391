"""The conformance suite for every registered reducer: the checks shipped in
:mod:`tcscframe.testing.reducer_checks`, so that a third-party plugin runs exactly these
(``pytest --pyargs tcscframe.testing``)."""

from tcscframe.testing import parametrize_with_checks, run_check


@parametrize_with_checks(kinds=["reducer"])
def test_reducers_conform(kind, name, check, tmp_path):
    run_check(kind, name, check, tmp_path)
