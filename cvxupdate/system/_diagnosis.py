"""Identifiability of a stacked system before it is solved (Eq. 21 and the rank of ``L``)."""

from __future__ import annotations

from ..errors import IdentifiabilityError
from ._identifiability import Identifiability
from ._linear_system import LinearSystem

__all__ = ["check_identifiable", "diagnose"]


def diagnose(system: LinearSystem) -> Identifiability:
    """Diagnose the stacked system ``L s = r`` of :func:`cvxupdate.build_system` (Eq. 21 and the rank of ``L``)."""
    return system.diagnosis()


def check_identifiable(system: LinearSystem, *, allow_rank_deficient: bool = False) -> Identifiability:
    """Diagnose ``L`` and raise unless it has full column rank.

    Checks the counting condition ``q >= p`` (Eq. 21), the groups that do not
    act on the data, and then the rank of the column-scaled ``L``. This is the
    one place where a solve decides whether a rank-deficient system is an error.

    Parameters
    ----------
    system : LinearSystem
    allow_rank_deficient : bool, default False
        True for solves that pick one solution of a rank-deficient system
        (regularized ones): the diagnosis is returned without raising.

    Returns
    -------
    Identifiability
        See :func:`cvxupdate.identifiability`.

    Raises
    ------
    IdentifiabilityError
        With the number of missing equations and the modes or test DOFs that
        would supply them, or with the groups that the data cannot tell apart.
    """
    if not isinstance(system, LinearSystem):
        raise IdentifiabilityError(f"system must be a LinearSystem from build_system(), got {type(system).__name__}")
    return diagnose(system).require(allow_rank_deficient=allow_rank_deficient)
