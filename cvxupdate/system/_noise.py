"""The measurement-noise model of modal test data, stated in the units a test engineer knows.

A :class:`NoiseModel` gives the covariance of the measured eigenvalues and of
each measured mode shape (at the test DOFs), which the Fisher information and
Cramer-Rao bound (:func:`cvxupdate.crlb`), the maximum-likelihood refinement
(``cu.update(..., refine="ml")``) and the covariance of the equation-error
estimators use.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._linalg._checks import readonly, real_array, real_scalar
from ..errors import DataError
from ..modal._modal_data import ModalData

__all__ = ["SHAPE_UNITS", "NoiseModel", "as_noise_model"]

#: How :attr:`NoiseModel.shapes` is stated: a fraction of each mode's largest measured entry, or
#: in the units of the shapes themselves.
SHAPE_UNITS = ("peak", "absolute")


@dataclass(frozen=True, eq=False)
class NoiseModel:
    """Independent Gaussian noise on the measured frequencies and mode shapes.

    Parameters
    ----------
    frequency : float, optional
        Relative standard deviation of each natural frequency (0.005 for 0.5 %);
        the eigenvalue ``lambda = omega^2`` then has the standard deviation
        ``2 * frequency * lambda`` (first order). None: the eigenvalues carry no
        information (unless ``eigenvalue_covariance`` is given).
    shapes : float or array_like, optional
        Standard deviation of the shape entries: one number, one per test DOF
        ``(r,)``, or one per entry ``(r, m)``; a fraction of each mode's largest
        measured ``|entry|`` when ``shape_units="peak"``, in the shapes' own
        units when ``"absolute"``. None: the shapes carry no information
        (unless ``shape_covariance`` is given).
    shape_units : {"peak", "absolute"}, default "peak"
    eigenvalue_covariance : (m, m) array_like, optional
        The full covariance of the measured eigenvalues, in (rad/s)^4; replaces ``frequency``.
    shape_covariance : (m, r, r) array_like, optional
        The full covariance of each mode's shape entries (modes independent of
        each other), in the shapes' units squared; replaces ``shapes``.

    Raises
    ------
    DataError
        On a negative or non-finite standard deviation, an unknown
        ``shape_units``, a covariance that is not symmetric positive
        semidefinite, or a model of no noise at all.

    Examples
    --------
    >>> import cvxupdate as cu
    >>> noise = cu.NoiseModel(frequency=0.005, shapes=0.03)   # 0.5 % on f, 3 % of each mode's peak
    >>> data = cu.problems.kabe_8dof().exact_modes(2)
    >>> noise.eigenvalue_covariance_of(data).shape, noise.shape_covariance_of(data, 0).shape
    ((2, 2), (8, 8))
    """

    frequency: float | None = None
    shapes: Any = None
    shape_units: str = "peak"
    eigenvalue_covariance: Any = None
    shape_covariance: Any = None

    def __post_init__(self) -> None:
        if self.frequency is not None:
            object.__setattr__(self, "frequency", _non_negative(self.frequency, "NoiseModel.frequency"))
        if self.shapes is not None:
            values = real_array(self.shapes, "NoiseModel.shapes", DataError, "must be standard deviations")
            if values.ndim > 2 or not np.all(np.isfinite(values)) or np.any(values < 0):
                raise DataError("NoiseModel.shapes must be finite standard deviations >= 0: a number, (r,) or (r, m)")
            object.__setattr__(self, "shapes", readonly(values.copy()))
        if not (isinstance(self.shape_units, str) and self.shape_units in SHAPE_UNITS):
            raise DataError(f"NoiseModel.shape_units must be one of {list(SHAPE_UNITS)}, got {self.shape_units!r}")
        if self.eigenvalue_covariance is not None:
            cov = _covariance(self.eigenvalue_covariance, "NoiseModel.eigenvalue_covariance")
            object.__setattr__(self, "eigenvalue_covariance", cov)
        if self.shape_covariance is not None:
            stack = real_array(self.shape_covariance, "NoiseModel.shape_covariance", DataError, "must be (m, r, r)")
            if stack.ndim != 3:
                raise DataError(
                    f"NoiseModel.shape_covariance must be (m, r, r), one covariance per mode, got {stack.shape}"
                )
            covs = np.stack([_covariance(block, f"NoiseModel.shape_covariance[{i}]") for i, block in enumerate(stack)])
            object.__setattr__(self, "shape_covariance", readonly(covs))
        if self.frequency is None and self.eigenvalue_covariance is None and self.shapes is None:
            if self.shape_covariance is None:
                raise DataError("a NoiseModel needs frequency, shapes, eigenvalue_covariance or shape_covariance")

    @property
    def uses_eigenvalues(self) -> bool:
        """Whether the eigenvalues carry information (a frequency noise or covariance is given)."""
        return self.frequency is not None or self.eigenvalue_covariance is not None

    @property
    def uses_shapes(self) -> bool:
        """Whether the shapes carry information (a shape noise or covariance is given)."""
        return self.shapes is not None or self.shape_covariance is not None

    def eigenvalue_covariance_of(self, data: ModalData) -> np.ndarray:
        """The (m, m) covariance of the measured eigenvalues (zero when they carry no noise model).

        Raises
        ------
        DataError
            If ``eigenvalue_covariance`` does not fit the data's ``m`` modes.
        """
        m = data.n_modes
        if self.eigenvalue_covariance is not None:
            if self.eigenvalue_covariance.shape != (m, m):
                raise DataError(
                    f"NoiseModel.eigenvalue_covariance is {self.eigenvalue_covariance.shape}, the data have {m} modes"
                )
            return np.array(self.eigenvalue_covariance)
        level = 0.0 if self.frequency is None else float(self.frequency)
        with np.errstate(over="ignore"):  # an absurd level overflows: refused by name below
            variances = (2.0 * level * data.eigenvalues) ** 2
        return _finite_covariance(np.diag(variances), "NoiseModel.frequency")

    def shape_covariance_of(self, data: ModalData, mode: int) -> np.ndarray:
        """The (r, r) covariance of measured mode ``mode`` at the test DOFs (in the shapes' units).

        Raises
        ------
        DataError
            If the stated noise does not fit the data's ``r`` test DOFs and ``m`` modes.
        """
        r, m = data.shapes.shape
        if self.shape_covariance is not None:
            if self.shape_covariance.shape != (m, r, r):
                raise DataError(
                    f"NoiseModel.shape_covariance is {self.shape_covariance.shape}, the data need ({m}, {r}, {r})"
                )
            return np.array(self.shape_covariance[mode])
        if self.shapes is None:
            return np.zeros((r, r))
        values = self.shapes
        if values.ndim == 2:
            if values.shape != (r, m):
                raise DataError(f"NoiseModel.shapes is {values.shape}, the data are ({r}, {m})")
            values = values[:, mode]
        elif values.ndim == 1 and values.shape != (r,):
            raise DataError(f"NoiseModel.shapes has {values.size} entries, the data have {r} test DOFs")
        sd = np.broadcast_to(values, (r,)).astype(np.float64)
        if self.shape_units == "peak":
            sd = sd * float(np.abs(data.shapes[:, mode]).max())
        with np.errstate(over="ignore"):  # an absurd level overflows: refused by name below
            variances = sd**2
        return _finite_covariance(np.diag(variances), "NoiseModel.shapes")

    def select(self, modes: list[int]) -> NoiseModel:
        """The noise model of ``data.select(modes)``: per-mode values and covariances of those modes."""
        shapes = self.shapes
        if shapes is not None and shapes.ndim == 2:
            shapes = shapes[:, modes]
        eigen = None if self.eigenvalue_covariance is None else self.eigenvalue_covariance[np.ix_(modes, modes)]
        shape_cov = None if self.shape_covariance is None else self.shape_covariance[modes]
        return NoiseModel(self.frequency, shapes, self.shape_units, eigen, shape_cov)

    def __repr__(self) -> str:
        parts = []
        if self.frequency is not None:
            parts.append(f"frequency={self.frequency:g}")
        if self.shapes is not None:
            shown = f"{float(self.shapes):g}" if self.shapes.ndim == 0 else f"array{self.shapes.shape}"
            parts.append(f"shapes={shown} ({self.shape_units})")
        if self.eigenvalue_covariance is not None:
            parts.append(f"eigenvalue_covariance={self.eigenvalue_covariance.shape}")
        if self.shape_covariance is not None:
            parts.append(f"shape_covariance={self.shape_covariance.shape}")
        return f"NoiseModel({', '.join(parts)})"


def as_noise_model(noise: Any, name: str = "noise") -> NoiseModel:
    """A :class:`NoiseModel` from one, a mapping of its fields, a shape level, or ``(shapes, frequency)``.

    The pair is that of :func:`cvxupdate.monte_carlo`: shape noise as a fraction
    of each mode's peak and the relative frequency noise.

    Raises
    ------
    DataError
        If ``noise`` is none of these.
    """
    if isinstance(noise, NoiseModel):
        return noise
    if isinstance(noise, Mapping):
        try:
            return NoiseModel(**noise)
        except TypeError as exc:
            raise DataError(f"{name}: {exc}") from None
    if isinstance(noise, (tuple, list)) and len(noise) == 2:
        shapes, frequency = (_non_negative(value, name) for value in noise)
        return NoiseModel(frequency=frequency, shapes=shapes)
    if isinstance(noise, (int, float, np.integer, np.floating)) and not isinstance(noise, bool):
        return NoiseModel(shapes=_non_negative(noise, name))
    raise DataError(
        f"{name} must be a NoiseModel, a mapping of its fields, a shape level or (shapes, frequency), got {noise!r}"
    )


def _non_negative(value: Any, name: str) -> float:
    return real_scalar(value, name, DataError, low=0.0)


def _finite_covariance(covariance: np.ndarray, name: str) -> np.ndarray:
    """``covariance`` when its variances are finite; a noise level whose square overflows is a DataError."""
    if not np.all(np.isfinite(covariance)):
        raise DataError(f"{name}: the noise level is so large that its variance overflows; give a realistic level")
    return covariance


def _covariance(value: Any, name: str) -> np.ndarray:
    matrix = real_array(value, name, DataError, "must be a covariance matrix")
    if matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1] or not np.all(np.isfinite(matrix)):
        raise DataError(f"{name} must be a finite square matrix, got shape {matrix.shape}")
    if not np.allclose(matrix, matrix.T, rtol=1e-10, atol=0.0):
        raise DataError(f"{name} must be symmetric")
    if matrix.size and np.linalg.eigvalsh(matrix)[0] < -1e-12 * max(float(np.abs(matrix).max()), 1e-300):
        raise DataError(f"{name} must be positive semidefinite")
    return readonly(np.array(matrix, dtype=np.float64))
