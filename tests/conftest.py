import importlib
import pkgutil

import pytest
from hypothesis import HealthCheck, settings

import cvxupdate as cu


def _import_every_library_module() -> None:
    """Import all of cvxupdate before any test runs.

    Hypothesis mixes constants taken from the source of every local module
    already imported into the values it draws; the examples would otherwise
    depend on which tests (and so which lazily imported modules) ran first,
    or on running one file alone.
    """
    for module in pkgutil.walk_packages(cu.__path__, "cvxupdate."):
        if module.name.rsplit(".", 1)[-1] != "__main__":
            importlib.import_module(module.name)


_import_every_library_module()

#: The one hypothesis profile of the suite: the same examples on every run, machine and test order, no
#: example database, no deadline. Every ``@settings(...)`` in the tests derives from it (``settings()``
#: starts from the loaded profile).
settings.register_profile(
    "pinned",
    derandomize=True,
    max_examples=40,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
settings.load_profile("pinned")


@pytest.fixture(scope="session")
def kabe():
    return cu.problems.kabe_8dof()


@pytest.fixture(scope="session")
def tam():
    return cu.problems.kabe_tam()
