"""The suite's own settings (conftest.py at the root of the project)."""

import os

import pytest


@pytest.mark.skipif("PYTEST_XDIST_WORKER" not in os.environ, reason="only an xdist worker inherits the setting")
def test_an_xdist_worker_has_one_blas_thread_where_the_caller_chose_none():
    # Set by the root conftest.py before the workers start, where the caller had not set it: two workers
    # with one OpenBLAS thread per core each spin idle threads on a 2-core box.
    assert "CVXUPDATE_TEST_THREAD_POOLS" in os.environ, "the root conftest.py's hook did not run"
    chosen = [name for name in os.environ["CVXUPDATE_TEST_THREAD_POOLS"].split(",") if name]
    assert all(os.environ[name] == "1" for name in chosen)
    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        assert name in os.environ  # one or the caller's own
