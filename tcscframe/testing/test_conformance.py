"""The conformance checks on every installed plugin: ``pytest --pyargs tcscframe.testing``."""

import pytest

from tcscframe.testing.checks import parametrize_with_checks, run_check


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    # the checks' matrices are small, where BLAS threads only contend for the cores (as the
    # repository's own tests/conftest.py arranges with OPENBLAS_NUM_THREADS)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


@parametrize_with_checks()
def test_conformance(kind, name, check, tmp_path):
    run_check(kind, name, check, tmp_path)
