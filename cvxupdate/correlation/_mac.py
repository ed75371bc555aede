"""The modal assurance criterion and the modal scale factor, and the shape checks they share."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._linalg._checks import number_array
from ..errors import DataError
from ..modal._modal_data import ModalData

__all__ = ["mac", "modal_scale_factor", "model_mac"]


def model_mac(measured: np.ndarray, computed: np.ndarray) -> np.ndarray:
    """:func:`mac` of measured against computed modes at the test DOFs; 0 for a computed mode zero there.

    A model mode can vanish at the test DOFs (a local mode of unmeasured DOFs); it
    then resembles no measured mode. For the pairing of the iterative methods.
    """
    norms = np.linalg.norm(computed, axis=0)
    seen = norms > 0
    values = np.zeros((np.atleast_2d(measured.T).shape[0], computed.shape[1]))
    if seen.any():
        values[:, seen] = mac(measured, computed[:, seen])
    return values


def mac(phi_a: Any, phi_b: Any) -> np.ndarray:
    """The modal assurance criterion matrix ``MAC_ij = |a_i^H b_j|^2 / ((a_i^H a_i)(b_j^H b_j))``.

    Allemang and Brown (1982). Complex modes are compared through the modulus,
    so a mode and the same mode scaled by any nonzero (complex) factor have MAC 1.

    Parameters
    ----------
    phi_a : (n, m_a) array_like
        Mode shapes, one column per mode; a 1-D array is one mode.
    phi_b : (n, m_b) array_like
        Mode shapes at the same DOFs.

    Returns
    -------
    (m_a, m_b) numpy.ndarray
        Always 2-D, every entry in [0, 1].

    Raises
    ------
    DataError
        If the shapes are not 1-D or 2-D, not finite, have different numbers of
        rows, or contain an all-zero mode.

    Examples
    --------
    >>> import numpy as np, cvxupdate as cu
    >>> phi = np.array([[1.0, 1.0], [1.0, -1.0]])
    >>> cu.mac(phi, -3.0 * phi).round(12)
    array([[1., 0.],
           [0., 1.]])
    """
    a = checked_shapes(phi_a, "phi_a")
    b = checked_shapes(phi_b, "phi_b")
    if a.shape[0] != b.shape[0]:
        raise DataError(f"phi_a has {a.shape[0]} rows and phi_b has {b.shape[0]}; MAC compares shapes at the same DOFs")
    # Each column scaled to a largest entry of 1 first (MAC does not depend on a mode's scale):
    # shapes of 1e200 (or 1e-200) would otherwise overflow (underflow) in the products to NaN.
    a, b = a / np.abs(a).max(axis=0), b / np.abs(b).max(axis=0)
    cross = np.abs(a.conj().T @ b) ** 2
    norm_a = np.real(np.einsum("ij,ij->j", a.conj(), a))
    norm_b = np.real(np.einsum("ij,ij->j", b.conj(), b))
    return np.clip(cross / np.outer(norm_a, norm_b), 0.0, 1.0)


def modal_scale_factor(phi_ref: Any, phi: Any) -> np.ndarray:
    """The modal scale factor ``msf_j = phi_ref_j^T phi_j / (phi_j^T phi_j)`` of paired modes.

    ``msf_j * phi_j`` is the multiple of ``phi_j`` closest (least squares) to
    ``phi_ref_j``: the factor that puts a measured mode on the scale and sign
    of its analytical partner.

    Parameters
    ----------
    phi_ref, phi : (n, m) array_like
        Paired modes, column by column, at the same DOFs.

    Returns
    -------
    (m,) numpy.ndarray

    Raises
    ------
    DataError
        If the shapes do not have the same shape, or as :func:`mac`.
    """
    ref = checked_shapes(phi_ref, "phi_ref")
    other = checked_shapes(phi, "phi")
    if ref.shape != other.shape:
        raise DataError(f"phi_ref has shape {ref.shape} and phi {other.shape}; give paired modes column by column")
    ref_scale, other_scale = np.abs(ref).max(axis=0), np.abs(other).max(axis=0)
    ref, other = ref / ref_scale, other / other_scale  # scaled first, as in mac: no overflow in the products
    with np.errstate(over="ignore"):
        factor = (ref_scale / other_scale) * (
            np.einsum("ij,ij->j", other.conj(), ref) / np.einsum("ij,ij->j", other.conj(), other)
        )
    if not np.all(np.isfinite(factor)):
        raise DataError("the modal scale factors overflow: phi_ref and phi differ in scale by more than 1e308")
    return factor


def checked_shapes(value: Any, name: str) -> np.ndarray:
    if isinstance(value, ModalData):
        return np.array(value.shapes)
    array = number_array(
        value,
        name,
        DataError,
        "must be an (n, m) array of mode shapes",
        "give real or complex numbers",
        complex_ok=True,
    )
    if array.ndim == 1:
        array = array[:, None]
    if array.ndim != 2 or 0 in array.shape:
        raise DataError(f"{name} must be a non-empty (n, m) array of mode shapes, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise DataError(f"{name} contains NaN or inf")
    zero = np.flatnonzero(~array.any(axis=0))
    if zero.size:
        raise DataError(f"{name} column {zero[0]} is all zero: a zero vector is not a mode shape; drop that column")
    return array


def real_shapes(value: Any, name: str) -> np.ndarray:
    array = checked_shapes(value, name)
    if np.iscomplexobj(array):
        raise DataError(f"{name} are complex; mass orthogonality needs real (normal) modes")
    return array


def modes_of(value: Any, name: str) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    if isinstance(value, ModalData):
        return np.array(value.shapes), np.array(value.eigenvalues), value.dofs
    return checked_shapes(value, name), None, None


def at_dofs(shapes: np.ndarray, own: np.ndarray | None, wanted: np.ndarray | None, rows: int) -> np.ndarray:
    """The rows of ``shapes`` (with DOFs ``own``) at the DOFs ``wanted`` of the measured modes."""
    if wanted is None and own is None:
        if shapes.shape[0] != rows:
            raise DataError(f"measured modes have {rows} rows and analytical ones {shapes.shape[0]}")
        return shapes
    own_dofs = np.arange(shapes.shape[0]) if own is None else own
    wanted_dofs = np.arange(rows) if wanted is None else wanted
    position = {int(d): i for i, d in enumerate(own_dofs)}
    missing = [int(d) for d in wanted_dofs if int(d) not in position]
    if missing:
        raise DataError(f"the analytical modes have no rows for the measured DOFs {missing[:10]}")
    return shapes[[position[int(d)] for d in wanted_dofs]]
