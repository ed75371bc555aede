"""Measured modal data, and the normal modes of a model."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._linalg._checks import finite_vector, index_scalar, index_vector, readonly, real_array
from ..errors import DataError

__all__ = ["ModalData"]


@dataclass(frozen=True, eq=False)
class ModalData:
    """Measured mode shapes and eigenvalues at the test DOFs.

    Parameters
    ----------
    shapes : (r, m) array_like
        Mode shapes, one column per mode, one row per test DOF. A 1-D array is
        one mode.
    eigenvalues : (m,) array_like
        Eigenvalues ``lambda = omega**2`` in (rad/s)**2, positive.
        Use :meth:`from_hz` or :meth:`from_omega` for frequencies.
    dofs : (r,) array_like of int, optional
        The model DOF (0-based) of every row of ``shapes``; all DOFs in order
        when None.

    Raises
    ------
    DataError
        On shapes that are not 2-D, complex or not finite; eigenvalues that are
        not positive and finite or do not match the number of modes; DOFs that
        are negative, repeated or do not match the rows of ``shapes``.
    """

    shapes: Any
    eigenvalues: Any
    dofs: Any = None

    def __post_init__(self) -> None:
        shapes = real_array(
            self.shapes, "shapes", DataError, "must be a real (r, m) array", "give real (normal) mode shapes"
        )
        if shapes.ndim == 1:
            shapes = shapes[:, None]
        if shapes.ndim != 2 or 0 in shapes.shape:
            raise DataError(f"shapes must be a non-empty (r, m) array, got shape {shapes.shape}")
        bad = np.argwhere(~np.isfinite(shapes))
        if bad.size:
            raise DataError(f"shapes contain NaN or inf (first at row {bad[0][0]}, mode {bad[0][1]})")
        n_rows, n_modes = shapes.shape
        eigenvalues = finite_vector(self.eigenvalues, "eigenvalues", DataError)
        if eigenvalues.shape[0] != n_modes:
            raise DataError(
                f"eigenvalues has {eigenvalues.shape[0]} entries but shapes has {n_modes} mode columns "
                "(shapes must be (r, m): one row per test DOF, one column per mode)"
            )
        eigenvalues = _positive(eigenvalues, "eigenvalues", "(rad/s)^2")
        zero_modes = np.flatnonzero(~shapes.any(axis=0))
        if zero_modes.size:
            raise DataError(f"shapes column {zero_modes[0]} is all zero")
        object.__setattr__(self, "shapes", readonly(shapes))
        object.__setattr__(self, "eigenvalues", eigenvalues)
        dofs = None if self.dofs is None else index_vector(self.dofs, "dofs", DataError)
        if dofs is not None and dofs.shape[0] != n_rows:
            raise DataError(f"dofs has {dofs.shape[0]} entries but shapes has {n_rows} rows; give one DOF per row")
        object.__setattr__(self, "dofs", dofs)

    @classmethod
    def from_hz(cls, shapes: Any, frequencies_hz: Any, dofs: Any = None) -> ModalData:
        """Build from natural frequencies in Hz: ``lambda = (2 pi f)**2``.

        Parameters
        ----------
        shapes : (r, m) array_like
        frequencies_hz : (m,) array_like
            Positive natural frequencies in Hz.
        dofs : (r,) array_like of int, optional

        Returns
        -------
        ModalData

        Raises
        ------
        DataError
            If a frequency is not positive and finite, or as :class:`ModalData`.
        """
        return cls(shapes, _squared(_positive(frequencies_hz, "frequencies_hz"), "frequencies_hz", 2.0 * np.pi), dofs)

    @classmethod
    def from_omega(cls, shapes: Any, omega: Any, dofs: Any = None) -> ModalData:
        """Build from circular natural frequencies in rad/s: ``lambda = omega**2``.

        Parameters
        ----------
        shapes : (r, m) array_like
        omega : (m,) array_like
            Positive circular frequencies in rad/s.
        dofs : (r,) array_like of int, optional

        Returns
        -------
        ModalData

        Raises
        ------
        DataError
            If a frequency is not positive and finite, or as :class:`ModalData`.
        """
        return cls(shapes, _squared(_positive(omega, "omega"), "omega"), dofs)

    @property
    def n_modes(self) -> int:
        """Number of modes ``m``."""
        return self.shapes.shape[1]

    @property
    def n_rows(self) -> int:
        """Number of measured DOFs ``r``."""
        return self.shapes.shape[0]

    @property
    def omega(self) -> np.ndarray:
        """Circular natural frequencies in rad/s."""
        return np.sqrt(self.eigenvalues)

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies in Hz."""
        return self.omega / (2.0 * np.pi)

    def model_dofs(self, n_dof: int) -> np.ndarray:
        """Return the model DOF of every row, checked against a model of ``n_dof`` DOFs.

        Raises
        ------
        DataError
            If the rows do not fit a model of ``n_dof`` DOFs.
        """
        n_dof = index_scalar(n_dof, "n_dof", DataError)
        if self.dofs is None:
            if self.n_rows != n_dof:
                raise DataError(
                    f"shapes has {self.n_rows} rows but the model has {n_dof} DOFs; "
                    "pass dofs= to say which DOFs were measured"
                )
            return readonly(np.arange(n_dof))
        outside = self.dofs[(self.dofs >= n_dof)]
        if outside.size:
            raise DataError(f"dofs {outside.tolist()} are out of range for a model with {n_dof} DOFs (0-based)")
        return self.dofs

    def select(self, modes: Any) -> ModalData:
        """Return the data of some of the modes.

        Parameters
        ----------
        modes : sequence of int
            0-based mode indices, in the order wanted.

        Returns
        -------
        ModalData

        Raises
        ------
        DataError
            If an index is out of range or repeated.
        """
        index = index_vector(modes, "modes", DataError, upper=self.n_modes, what="mode")
        if index.size == 0:
            raise DataError("modes is empty; select at least one mode")
        return ModalData(self.shapes[:, index], self.eigenvalues[index], self.dofs)

    def at_dofs(self, dofs: Any) -> ModalData:
        """Return the data restricted to some model DOFs (e.g. the test DOFs).

        Parameters
        ----------
        dofs : sequence of int
            Model DOFs (0-based), each present in this data; the rows of the
            result follow their order.

        Returns
        -------
        ModalData

        Raises
        ------
        DataError
            If a DOF is invalid or not in this data.
        """
        wanted = index_vector(dofs, "dofs", DataError)
        available = np.arange(self.n_rows) if self.dofs is None else self.dofs
        position = {int(d): i for i, d in enumerate(available)}
        missing = [int(d) for d in wanted if int(d) not in position]
        if missing:
            raise DataError(f"dofs {missing} are not in this data")
        rows = [position[int(d)] for d in wanted]
        return ModalData(self.shapes[rows], self.eigenvalues, wanted)

    def __repr__(self) -> str:
        dofs = "all" if self.dofs is None else self.dofs.tolist()
        return (
            f"ModalData(n_rows={self.n_rows}, n_modes={self.n_modes}, dofs={dofs}, "
            f"omega={np.array2string(self.omega, precision=4)})"
        )


def _positive(values: Any, name: str, unit: str = "") -> np.ndarray:
    """Check a finite vector of positive values (eigenvalues, frequencies) and return it read-only."""
    vector = finite_vector(values, name, DataError)
    bad = np.flatnonzero(vector <= 0)
    if bad.size:
        in_unit = f" {unit}" if unit else ""
        raise DataError(f"{name} must be positive{in_unit}; mode {bad[0]} has {vector[bad[0]]:.6g}")
    return vector


def _squared(values: np.ndarray, name: str, factor: float = 1.0) -> np.ndarray:
    """``(factor * values)**2``, refusing frequencies whose eigenvalue overflows to inf."""
    with np.errstate(over="ignore"):
        squared = (factor * values) ** 2
    if not np.all(np.isfinite(squared)):
        first = int(np.flatnonzero(~np.isfinite(squared))[0])
        raise DataError(f"{name} is too large: mode {first}'s eigenvalue overflows to inf; check the units")
    return squared
