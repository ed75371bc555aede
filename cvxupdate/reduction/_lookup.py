"""The ``reduction=`` argument: names, ``(name, options)``, a Reduction or a callable."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .._linalg._checks import integer_scalar
from ..errors import DataError
from ..model._parameterized import ParameterizedModel
from ._base import Reduction, ReductionSpec, identity
from ._guyan import guyan
from ._irs import irs
from ._serep import serep

__all__ = ["REDUCTIONS", "resolve_reduction", "serep_modes"]

#: The reductions ``reduction=`` accepts by name.
REDUCTIONS = ("guyan", "irs", "serep")

#: The builder of each named reduction.
_BUILDERS: dict[str, Callable[..., Reduction]] = {"guyan": guyan, "irs": irs, "serep": serep}


def resolve_reduction(
    spec: ReductionSpec, model: ParameterizedModel, dofs: np.ndarray, *, n_measured: int | None = None
) -> Reduction:
    """Turn a ``reduction=`` argument into a :class:`Reduction` for these test DOFs.

    Names and callables build the reduction from ``model``'s nominal stiffness
    (so ``resolve_reduction(spec, model.with_nominal(theta), dofs)`` rebuilds it
    at ``theta``). When ``dofs`` covers every DOF, no reduction is done whatever
    ``spec`` says. ``n_measured``, the number of measured modes ``m``, sets
    SEREP's number of retained modes when ``spec`` names ``"serep"`` without
    ``n_modes`` (:func:`serep_modes`).

    Raises
    ------
    DataError
        On an unknown name, malformed options, or a reduction built for other
        test DOFs or another model.
    """
    name, options = _split_spec(spec)
    measured = None if n_measured is None else integer_scalar(n_measured, "n_measured", DataError, low=1)
    if dofs.size == model.n_dof:
        return identity(model, dofs)
    if spec is None:
        raise DataError(
            f"the modes are measured at {dofs.size} of {model.n_dof} DOFs; "
            "pass reduction='guyan' (or 'irs', 'serep') to reduce the model to the test DOFs"
        )
    if isinstance(spec, Reduction):
        reduction = spec
    elif name is not None:
        if name == "serep" and "n_modes" not in options and measured is not None:
            options["n_modes"] = serep_modes(measured, model.n_groups, dofs.size)
        try:
            reduction = _BUILDERS[name](model, dofs, **options)
        except TypeError as exc:
            raise DataError(f"reduction {name!r} does not take options {sorted(options)}: {exc}") from None
    else:
        # _split_spec gives every name and (name, options) pair a name: what is left is the callable.
        assert callable(spec), f"reduction spec {spec!r} has no name and is not callable"
        reduction = spec(model, dofs)
        if not isinstance(reduction, Reduction):
            raise DataError(f"the reduction callable returned {type(reduction).__name__}, not a Reduction")
    if reduction.n_dof != model.n_dof or not np.array_equal(reduction.dofs, dofs):
        raise DataError("the reduction was built for other test DOFs or another model than the data")
    return reduction


def serep_modes(n_measured: int, n_groups: int, n_test_dofs: int) -> int:
    """SEREP's default number of retained modes when the measured modes are known.

    ``min(r, max(4 m, ceil(p / m) + 1))``: the measured band and three times as
    many modes above it (all ``r`` on small problems: Problem 2 keeps its 5),
    and enough that the ``m`` measured modes supply more than ``p``
    equations (each gives only ``k`` independent ones). Retaining all ``r``
    (the direct call's default) makes ``Phi_a`` as ill-conditioned as the
    highest retained mode: condition 1.1e12 with 300 test DOFs of the
    9,600-DOF benchmark truss, where SEREP then refused the case.

    Raises
    ------
    DataError
        If an argument is not a positive whole number.
    """
    m = integer_scalar(n_measured, "n_measured", DataError, low=1)
    p = integer_scalar(n_groups, "n_groups", DataError, low=1)
    r = integer_scalar(n_test_dofs, "n_test_dofs", DataError, low=1)
    return min(r, max(4 * m, -(-p // m) + 1))


def _split_spec(spec: ReductionSpec) -> tuple[str | None, dict[str, Any]]:
    """Check the form of a ``reduction=`` argument; return its name and options (None for the other forms)."""
    if isinstance(spec, tuple):
        if len(spec) != 2 or not isinstance(spec[0], str) or not isinstance(spec[1], Mapping):
            raise DataError(
                f"a reduction with options is a pair (name, mapping), e.g. ('serep', {{'n_modes': 3}}); got {spec!r}"
            )
        name, options = spec[0], dict(spec[1])
        if "theta" in options:
            raise DataError(
                "reduction options may not set theta; the reduction is built from the model's nominal values"
            )
    elif isinstance(spec, str):
        name, options = spec, {}
    elif spec is None or isinstance(spec, Reduction) or callable(spec):
        return None, {}
    else:
        raise DataError(f"reduction must be None, a name, (name, options), a Reduction or a callable, got {spec!r}")
    if name not in REDUCTIONS:
        raise DataError(f"unknown reduction {name!r}; choose one of {list(REDUCTIONS)} or None")
    return name, options
