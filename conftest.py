"""Settings shared by every path the suite collects (tests/, docs/, README.md and the package's doctests)."""

import os

import pytest

#: The BLAS and OpenMP thread pools each pytest-xdist worker may start.
_THREAD_POOL_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

#: The environment variable that names (comma-separated) the ones this file set.
SET_BY_CONFTEST = "CVXUPDATE_TEST_THREAD_POOLS"


def pytest_configure(config: pytest.Config) -> None:
    """Give each xdist worker one BLAS thread, unless the caller chose otherwise.

    ``-n auto`` starts one worker per core; each would otherwise start one OpenBLAS thread per
    core, and the idle ones spin. On the 2-core box the suite took 115 s that way and 67 s with
    one thread per worker (the same run otherwise). The workers are spawned after this hook and
    inherit the environment; the controller runs no test.
    """
    if config.getoption("numprocesses", default=None) and not hasattr(config, "workerinput"):
        chosen = [name for name in _THREAD_POOL_VARIABLES if name not in os.environ]
        for name in chosen:
            os.environ[name] = "1"
        os.environ[SET_BY_CONFTEST] = ",".join(chosen)  # what the workers' own check may expect
