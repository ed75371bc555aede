"""The suite's own settings (conftest.py at the root of the project)."""

import os

import pytest


@pytest.mark.skipif("PYTEST_XDIST_WORKER" not in os.environ, reason="only an xdist worker inherits the setting")
def test_an_xdist_worker_has_a_bounded_blas_thread_pool():
    # Set by the root conftest.py before the workers start (unless the caller set it): two workers
    # with one OpenBLAS thread per core each spin idle threads on a 2-core box.
    assert os.environ.get("OPENBLAS_NUM_THREADS")
