"""Groups ``K_j`` from FE exports: per element set, per element, or by differencing two runs.

The parameterized model ``K(theta) = K_fixed + sum_j theta_j K_j`` (Eq. 3) needs
the stiffness of each group of elements. FE codes give it three ways:

(a) :func:`groups_from_sets`: one matrix per element set (Abaqus ``*MATRIX
    GENERATE, ELSET=``), each at its nominal property;
(b) :func:`groups_from_elements`: one matrix per element (ANSYS ``.emat``)
    and a map from element to group (by material, type, section or component);
(c) :func:`groups_from_differences`: a nominal export and one export per element
    set with that set's property multiplied by a known factor (any FE code):
    ``K_j = (K_scaled - K_nominal) / ((scale - 1) theta0_j)``, exact for a
    property the stiffness is linear in (Young's modulus, a spring constant).

Each returns an :class:`FEModel`: the :class:`~cvxupdate.ParameterizedModel`,
its DOF labels and the element sets that had no effect on the stiffness.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg

from .._defaults import FE_DIFFERENCE_RTOL, FE_PSD_DENSE_LIMIT, FE_PSD_RTOL
from .._linalg._checks import describe, real_scalar
from ..errors import ModelError
from ..model._parameterized import ParameterizedModel
from ._fe_export import FEMatrices, LabelledMatrix, labels_differ
from ._labels import DofLabels

__all__ = ["FEModel", "groups_from_differences", "groups_from_elements", "groups_from_sets"]

Export = LabelledMatrix | FEMatrices


@dataclass(frozen=True, eq=False)
class FEModel:
    """A parameterized model built from FE exports.

    Attributes
    ----------
    model : ParameterizedModel
    labels : DofLabels
        Node and component of every model DOF.
    no_effect : tuple of str
        Element sets (groups) whose matrix was zero: left out of the model.
    sources : mapping
        The file each group was read from.
    """

    model: ParameterizedModel
    labels: DofLabels
    no_effect: tuple[str, ...] = ()
    sources: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))

    def __post_init__(self) -> None:
        if not isinstance(self.model, ParameterizedModel):
            raise ModelError(f"FEModel: model must be a ParameterizedModel, got {describe(self.model)}")
        _optional_labels(self.labels, "FEModel: labels", required=True)
        if len(self.labels) != self.model.n_dof:
            raise ModelError(f"FEModel: {len(self.labels)} DOF labels for a model of {self.model.n_dof} DOFs")
        if not isinstance(self.no_effect, (tuple, list)) or not all(isinstance(n, str) for n in self.no_effect):
            raise ModelError(f"FEModel: no_effect must be a tuple of group names, got {describe(self.no_effect)}")
        if not isinstance(self.sources, Mapping) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in self.sources.items()
        ):
            raise ModelError(f"FEModel: sources must map group names to strings, got {describe(self.sources)}")
        object.__setattr__(self, "no_effect", tuple(self.no_effect))
        object.__setattr__(self, "sources", MappingProxyType(dict(self.sources)))


def groups_from_differences(
    nominal: FEMatrices,
    scaled: Mapping[str, Export],
    scale: float | Mapping[str, float],
    *,
    theta0: Mapping[str, float] | None = None,
) -> FEModel:
    """The groups from a nominal export and one export per set with its property scaled.

    ``K_j = (K_scaled_j - K_nominal) / ((scale_j - 1) theta0_j)`` and
    ``K_fixed = K_nominal - sum_j theta0_j K_j``, so that ``K(theta0)`` is the
    nominal stiffness and ``theta_j / theta0_j`` the factor on set ``j``'s property.

    Parameters
    ----------
    nominal : FEMatrices
        The nominal run: stiffness, mass and DOF labels.
    scaled : mapping of str to LabelledMatrix or FEMatrices
        Group name -> the run with that set's property multiplied by ``scale``.
    scale : float or mapping of str to float
        The factor (not 1), one for all or one per group.
    theta0 : mapping of str to float, optional
        The nominal property of each group (e.g. its Young's modulus); 1.0 for
        every group when omitted, so that ``theta`` is the factor on the nominal.

    Returns
    -------
    FEModel
        ``no_effect`` lists the sets whose scaled run did not change the stiffness
        beyond ``FE_DIFFERENCE_RTOL * max|K_nominal|`` (left out of the model).

    Raises
    ------
    ModelError
        If the nominal export has no mass, an export's DOF labels differ from
        the nominal's, a scale is 1 or not finite, a difference is not symmetric
        or not positive semidefinite (the property is not one the stiffness is
        linear in, or the runs differ in more than that property), or no set has an effect.
    """
    _export(nominal, "nominal", (FEMatrices,))
    if nominal.mass is None:
        raise ModelError(f"{nominal.source}: the nominal export has no mass matrix")
    names = _names(scaled, "scaled")
    for name in names:
        _export(scaled[name], f"scaled[{name!r}]", (FEMatrices, LabelledMatrix))
    factors = _per_group(scale, names, "scale")
    values = _per_group(1.0 if theta0 is None else theta0, names, "theta0")
    k_nominal = sp.csr_array(nominal.stiffness, dtype=np.float64)
    noise = FE_DIFFERENCE_RTOL * _largest(k_nominal)
    groups, kept, nominal_values, no_effect, sources = [], [], [], [], {}
    for name in names:
        export = scaled[name]
        source = export.source or name
        labels = export.labels
        differs = labels_differ(labels, nominal.labels)
        if differs is not None:
            raise ModelError(f"group {name!r} ({source}): its DOF labels differ from the nominal export's: {differs}")
        if factors[name] == 1.0:
            raise ModelError(f"group {name!r}: scale must be a finite number other than 1, got {factors[name]}")
        matrix = export.stiffness if isinstance(export, FEMatrices) else export.matrix
        difference = _drop(sp.csr_array(matrix, dtype=np.float64) - k_nominal, noise)
        if difference.nnz == 0:
            no_effect.append(name)
            continue
        unit = _divide(difference, (factors[name] - 1.0) * values[name], f"group {name!r}", "(scale - 1) * theta0")
        _check_group(unit, f"group {name!r} ({source}, scale {factors[name]:g})")
        groups.append(unit)
        kept.append(name)
        nominal_values.append(values[name])
        sources[name] = source
    if not groups:
        raise ModelError(f"no scaled export changes the stiffness of {nominal.source}: every set has no effect")
    fixed = _drop(k_nominal - sum(v * g for v, g in zip(nominal_values, groups, strict=True)), noise)
    return _model(nominal.mass, groups, nominal_values, fixed, kept, nominal.labels, no_effect, sources)


def groups_from_sets(
    mass: LabelledMatrix,
    sets: Mapping[str, LabelledMatrix],
    theta0: Mapping[str, float] | None = None,
    *,
    total: LabelledMatrix | None = None,
    labels: DofLabels | None = None,
) -> FEModel:
    """The groups from one stiffness matrix per element set, each at its nominal property.

    ``K_j = K_set_j / theta0_j``; with ``total`` (the whole model's stiffness),
    ``K_fixed = total - sum_j K_set_j`` (the elements in no set).

    Parameters
    ----------
    mass : LabelledMatrix
    sets : mapping of str to LabelledMatrix
        Group name -> the set's stiffness (e.g. Abaqus ``*MATRIX GENERATE, ELSET=name``).
    theta0 : mapping of str to float, optional
        The nominal property of each set; 1.0 when omitted.
    total : LabelledMatrix, optional
    labels : DofLabels, optional
        The model's DOFs; the mass matrix's (or the total's) when omitted. Each
        matrix is aligned to them by label (a set's file may list fewer DOFs).

    Raises
    ------
    ModelError
        If a set has a DOF the model lacks, a matrix is not positive semidefinite,
        or the total minus the sets is not positive semidefinite.
    """
    _export(mass, "mass", (LabelledMatrix,))
    names = _names(sets, "sets")
    for name in names:
        _export(sets[name], f"sets[{name!r}]", (LabelledMatrix,))
    if total is not None:
        _export(total, "total", (LabelledMatrix,))
    _optional_labels(labels, "labels")
    values = _per_group(1.0 if theta0 is None else theta0, names, "theta0")
    target = labels if labels is not None else (total.labels if total is not None else mass.labels)
    mass_matrix = mass.align(target)
    set_matrices = {name: sets[name].align(target, where=f"set {name!r} ({sets[name].source})") for name in names}
    noise = FE_DIFFERENCE_RTOL * max(_largest(m) for m in set_matrices.values())
    kept = [name for name in names if _drop(set_matrices[name], noise).nnz]
    no_effect = [name for name in names if name not in kept]
    if not kept:
        raise ModelError("every element set's matrix is zero")
    groups = []
    for name in kept:
        _check_group(set_matrices[name], f"set {name!r} ({sets[name].source})")
        groups.append(_divide(set_matrices[name], values[name], f"set {name!r}", "theta0"))
    fixed = None
    if total is not None:
        fixed = _drop(total.align(target) - sum(set_matrices[name] for name in kept), noise)
        if fixed.nnz:
            _check_group(fixed, f"total ({total.source}) minus the sets")
    sources = {name: sets[name].source for name in kept}
    return _model(mass_matrix, groups, [values[n] for n in kept], fixed, kept, target, no_effect, sources)


def groups_from_elements(
    mass: LabelledMatrix,
    elements: Mapping[int, LabelledMatrix],
    group_of: Mapping[int, str],
    theta0: Mapping[str, float] | None = None,
    *,
    labels: DofLabels | None = None,
    constrained: DofLabels | None = None,
) -> FEModel:
    """The groups from one stiffness matrix per element and a map from element to group.

    Each group's matrix is the sum of its elements' (at their nominal property)
    divided by its ``theta0``; elements with no group make ``K_fixed``.

    Parameters
    ----------
    mass : LabelledMatrix
    elements : mapping of int to LabelledMatrix
        Element id -> its stiffness, labelled by its own DOFs (e.g. ANSYS ``.emat``).
    group_of : mapping of int to str
        Element id -> group name (e.g. from its material, type, section or component).
    theta0 : mapping of str to float, optional
        The nominal property of each group; 1.0 when omitted.
    labels : DofLabels, optional
        The model's DOFs; the mass matrix's when omitted.
    constrained : DofLabels, optional
        DOFs removed from the model as constrained (``FEMatrices.constrained`` of
        an ANSYS ``.full``): their rows and columns of the element matrices are dropped.

    Raises
    ------
    ModelError
        If ``group_of`` names an element that ``elements`` lacks, an element has a
        DOF that the model lacks and that is not constrained, or a group matrix is
        not positive semidefinite.
    """
    _export(mass, "mass", (LabelledMatrix,))
    if not isinstance(elements, Mapping) or not elements:
        raise ModelError(
            f"elements must be a non-empty mapping of element id to LabelledMatrix, got {describe(elements)}"
        )
    for element, matrix in elements.items():
        _export(matrix, f"elements[{element!r}]", (LabelledMatrix,))
    if not isinstance(group_of, Mapping) or not all(
        isinstance(e, (int, np.integer)) and not isinstance(e, bool) and isinstance(g, str) and g
        for e, g in group_of.items()
    ):
        raise ModelError(f"group_of must map element ids (integers) to group names, got {describe(group_of)}")
    _optional_labels(labels, "labels")
    _optional_labels(constrained, "constrained")
    target = labels if labels is not None else mass.labels
    unknown = sorted(set(group_of) - set(elements))
    if unknown:
        raise ModelError(f"group_of names element(s) {unknown[:10]} that the element matrices do not hold")
    names = list(dict.fromkeys(group_of[e] for e in sorted(group_of)))
    if not names:
        raise ModelError("group_of assigns no element to a group")
    values = _per_group(1.0 if theta0 is None else theta0, names, "theta0")
    n = len(target)
    sums = {name: sp.csr_array((n, n)) for name in [*names, None]}
    for element, matrix in elements.items():
        aligned = matrix.align(target, where=f"element {element}", dropped=constrained)
        sums[group_of.get(element)] = sums[group_of.get(element)] + aligned
    noise = FE_DIFFERENCE_RTOL * max(_largest(m) for m in sums.values())
    kept = [name for name in names if _drop(sums[name], noise).nnz]
    no_effect = [name for name in names if name not in kept]
    for name in kept:
        _check_group(sums[name], f"group {name!r}")
    fixed = sums[None] if sums[None].nnz else None
    groups = [_divide(sums[name], values[name], f"group {name!r}", "theta0") for name in kept]
    sources = {name: f"{sum(g == name for g in group_of.values())} elements" for name in kept}
    return _model(mass.align(target), groups, [values[n] for n in kept], fixed, kept, target, no_effect, sources)


def _model(mass, groups, nominal, fixed, names, labels, no_effect, sources) -> FEModel:
    model = ParameterizedModel(mass, groups, nominal, fixed=fixed, names=names)
    return FEModel(model, labels, tuple(no_effect), MappingProxyType(dict(sources)))


def _names(groups: Mapping[str, Any], what: str) -> list[str]:
    if not isinstance(groups, Mapping) or not groups:
        raise ModelError(f"{what} must be a non-empty mapping of group name to export")
    names = list(groups)
    bad = [name for name in names if not isinstance(name, str) or not name]
    if bad:
        raise ModelError(f"{what}: group names must be non-empty strings, got {bad}")
    return names


def _per_group(value: Any, names: Sequence[str], what: str) -> dict[str, float]:
    if isinstance(value, Mapping):
        missing = [name for name in names if name not in value]
        extra = sorted(set(value) - set(names))
        if missing or extra:
            raise ModelError(f"{what}: give one value per group {list(names)}; missing {missing}, unknown {extra}")
        out = {name: value[name] for name in names}
    else:
        out = dict.fromkeys(names, value)
    for name, v in out.items():
        out[name] = real_scalar(v, f"{what} of group {name!r}", ModelError, expected="a finite number")
        if what == "theta0" and out[name] == 0:
            raise ModelError(f"theta0 of group {name!r} is zero; the group matrix is divided by it")
    return out


def _export(value: Any, name: str, kinds: tuple[type, ...]) -> None:
    """Refuse an export argument that is not one of ``kinds`` (what the readers return)."""
    if not isinstance(value, kinds):
        wanted = " or ".join(kind.__name__ for kind in kinds)
        raise ModelError(f"{name} must be a {wanted} (what the readers of cvxupdate.io return), got {describe(value)}")


def _optional_labels(value: Any, name: str, *, required: bool = False) -> None:
    if not isinstance(value, DofLabels) and (required or value is not None):
        raise ModelError(f"{name} must be DofLabels{'' if required else ' or None'}, got {describe(value)}")


def _divide(matrix: sp.csr_array, divisor: float, where: str, what: str) -> sp.csr_array:
    """``matrix / divisor``, refusing a divisor that leaves no finite, non-zero matrix (overflow, underflow)."""
    largest = _largest(matrix)
    if not (np.isfinite(divisor) and np.isfinite(largest / divisor) and largest / divisor != 0.0):
        raise ModelError(
            f"{where}: dividing its matrix (largest entry {largest:.3g}) by {what} = {divisor:.3g} "
            "leaves no finite, non-zero matrix; give values of a sensible size"
        )
    return matrix / divisor


def _largest(matrix: sp.csr_array) -> float:
    return float(abs(matrix).max()) if matrix.nnz else 0.0


def _drop(matrix: Any, noise: float) -> sp.csr_array:
    """``matrix`` without the entries at or below ``noise`` in magnitude (the exports' printed digits)."""
    matrix = sp.csr_array(matrix, copy=True)  # the caller's (read-only) arrays are not changed
    matrix.data[np.abs(matrix.data) <= noise] = 0.0
    matrix.eliminate_zeros()
    return matrix


def _check_group(matrix: sp.csr_array, where: str) -> None:
    """Refuse a group matrix that is not symmetric or not positive semidefinite (``FE_PSD_RTOL``)."""
    largest = _largest(matrix)
    if abs(matrix - matrix.T).max() > FE_PSD_RTOL * largest if matrix.nnz else False:
        raise ModelError(f"{where}: the matrix is not symmetric")
    used = np.unique(matrix.tocoo().row)
    block = matrix[used][:, used]
    if block.shape[0] <= FE_PSD_DENSE_LIMIT:
        eigenvalues = scipy.linalg.eigvalsh(block.toarray())
        low, high = float(eigenvalues[0]), float(eigenvalues[-1])
    else:
        high = float(scipy.sparse.linalg.eigsh(block, k=1, which="LA", return_eigenvectors=False)[0])
        low = (
            float(
                scipy.sparse.linalg.eigsh(
                    block + high * sp.eye_array(block.shape[0]), k=1, which="SA", return_eigenvectors=False, tol=1e-6
                )[0]
            )
            - high
        )
    if low < -FE_PSD_RTOL * max(high, 0.0):
        raise ModelError(
            f"{where}: the matrix is not positive semidefinite (eigenvalue {low:.3e}, largest {high:.3e}); "
            "a group's stiffness must be: is the property one the stiffness is linear in, and do the runs "
            "differ only in it?"
        )
