"""The result module: one history record type, the status constants, the one spelling of method names."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.result import (
    DYNAMIC_RESIDUAL,
    MAX_ITER,
    METHOD_ALIASES,
    OPTIMAL,
    STALLED,
    STATUSES,
    IterationRecord,
    canonical_method,
)
from cvxupdate.solvers.bounds import snap_to_bounds, value_tolerance


def test_every_iterative_method_records_the_same_history_type():
    kabe = cu.problems.kabe_8dof()
    tam = cu.problems.kabe_tam()
    runs = [
        cu.update(tam.model, tam.exact_modes(2), reduction="serep", iterate=True),
        cu.methods.dynamic_residual(tam.model, tam.exact_modes(2)),
        cu.methods.sensitivity(kabe.model, kabe.exact_modes(2), max_iter=3),
    ]
    for result in runs:
        assert result.history and all(isinstance(record, IterationRecord) for record in result.history)
        assert result.status in STATUSES
    assert cu.iterated.IterationRecord is IterationRecord
    assert runs[2].history[0].damping is not None and runs[0].history[0].damping is None


def test_status_and_method_constants():
    assert (OPTIMAL, MAX_ITER, STALLED) == ("optimal", "max_iter", "stalled")
    assert canonical_method("dynamic_residual") == DYNAMIC_RESIDUAL == "dynamic-residual"
    assert canonical_method("normal") == "normal" and canonical_method(3) == 3
    assert all("_" not in spelling for spelling in METHOD_ALIASES.values())


@pytest.mark.parametrize("old", ["dynamic_residual", "dynamic-residual"])
def test_both_spellings_of_a_method_are_accepted(old):
    tam = cu.problems.kabe_tam()
    assert cu.update(tam.model, tam.exact_modes(2), method=old).method == "dynamic-residual"
    assert cu.identifiability(tam.model, tam.exact_modes(2), method=old).subject == "J"


def test_snap_to_bounds_puts_near_values_on_their_bound():
    lower, upper = np.array([0.0, 0.0, -np.inf]), np.array([1.0, np.inf, 5.0])
    theta = np.array([1e-12, 0.5, 5.0 - 1e-12])
    snapped, active = snap_to_bounds(theta, lower, upper, value_tolerance(theta, 1e-9))
    assert snapped.tolist() == [0.0, 0.5, 5.0] and active.tolist() == [-1, 0, 1]
    assert not snapped.flags.writeable and theta[0] == 1e-12  # the caller's array is left alone
