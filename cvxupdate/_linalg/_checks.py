"""Input checks shared by the public entry points.

Each helper validates one argument and returns a fresh, owned, read-only copy
so that no caller's array is ever mutated or aliased. Failures raise the
package's own errors with a message that names the argument.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._defaults import SYMMETRY_RTOL
from ..errors import CvxUpdateError

# numpy >= 1.25 has it in np.exceptions; older ones at the top level.
_ComplexWarning = getattr(np, "exceptions", np).ComplexWarning


def square_sparse(value: Any, name: str, error: type[CvxUpdateError], size: int | None = None) -> sp.csr_array:
    """Return ``value`` as an owned, read-only, finite, real, square, symmetric CSR array.

    Parameters
    ----------
    value : array_like or sparse matrix
        The matrix to check.
    name : str
        How the matrix is named in error messages (e.g. ``"groups[2]"``).
    error : type
        The package error raised on failure.
    size : int, optional
        Required number of rows and columns.
    """
    if sp.issparse(value):
        if len(value.shape) != 2:
            raise error(f"{name} must be a 2-D matrix, got a sparse array of shape {value.shape}")
        try:
            matrix = sp.csr_array(value, copy=True)
        except (TypeError, ValueError) as exc:
            raise error(f"{name} is not a numeric matrix: {exc}") from None
    else:
        dense = real_array(
            value, name, error, "is not a numeric matrix", "cvxupdate works with real symmetric matrices"
        )
        if dense.ndim != 2:
            raise error(f"{name} must be a 2-D matrix, got an array of shape {dense.shape}")
        matrix = sp.csr_array(dense)
    check_sparse_dtype(matrix, name, error, "cvxupdate works with real symmetric matrices")
    matrix = matrix.astype(np.float64)
    rows, cols = matrix.shape
    if rows != cols:
        raise error(f"{name} must be square, got shape {matrix.shape}")
    if size is not None and rows != size:
        raise error(f"{name} has shape {matrix.shape}, expected ({size}, {size}) like the mass matrix")
    if not np.all(np.isfinite(matrix.data)):
        coo = matrix.tocoo()
        first = np.flatnonzero(~np.isfinite(coo.data))[0]
        raise error(f"{name} contains NaN or inf (first at row {coo.row[first]}, column {coo.col[first]})")
    matrix.sum_duplicates()
    matrix.eliminate_zeros()
    asymmetry = abs(matrix - matrix.T).max() if matrix.nnz else 0.0
    scale = abs(matrix).max() if matrix.nnz else 0.0
    if asymmetry > SYMMETRY_RTOL * scale:
        raise error(
            f"{name} is not symmetric: max|A - A^T| = {asymmetry:.3g} against max|A| = {scale:.3g}; "
            "pass a symmetric matrix (e.g. (A + A.T) / 2 if the asymmetry is round-off)"
        )
    return readonly_sparse(matrix)


def real_matrix(value: Any, name: str, error: type[CvxUpdateError]) -> sp.csr_array:
    """Return any finite real 2-D matrix (dense or any sparse format, not necessarily square) as owned CSR."""
    if sp.issparse(value):
        if len(value.shape) != 2:
            raise error(f"{name} must be a 2-D matrix, got a sparse array of shape {value.shape}")
        check_sparse_dtype(value, name, error, "give a real matrix")
        matrix = sp.csr_array(value, dtype=np.float64, copy=True)
    else:
        dense = real_array(value, name, error, "is not a numeric matrix", "give a real matrix")
        if dense.ndim != 2:
            raise error(f"{name} must be a 2-D matrix, got an array of shape {dense.shape}")
        matrix = sp.csr_array(dense)
    if not np.all(np.isfinite(matrix.data)):
        raise error(f"{name} contains NaN or inf")
    return matrix


def readonly_sparse(matrix: sp.csr_array) -> sp.csr_array:
    """Mark the arrays behind a CSR array this package owns as read-only and return it."""
    for array in (matrix.data, matrix.indices, matrix.indptr):
        array.setflags(write=False)
    return matrix


#: The largest integer an int64 index holds.
INT64_MAX = int(np.iinfo(np.int64).max)

#: The Python and numpy types of a real number (bools, which are ints to Python, are refused separately).
_REAL_TYPES = (int, float, np.integer, np.floating)


def is_real_number(value: Any) -> bool:
    """True for an int or float (Python or numpy), False for bools, strings, complex and everything else."""
    return isinstance(value, _REAL_TYPES) and not isinstance(value, (bool, np.bool_))


def describe(value: Any) -> str:
    """A short repr for messages: a 400-digit integer is named by its length, not printed."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**30:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _range_text(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low:.6g}")
    if high is not None:
        parts.append(f"{'<' if high_open else '<='} {high:.6g}")
    return " and ".join(parts)


def real_scalar(
    value: Any,
    name: str,
    error: type[CvxUpdateError],
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    allow_inf: bool = False,
    hint: str = "",
    expected: str | None = None,
) -> float:
    """Return ``value`` as a float after checking it is a real number in range; else raise ``error``.

    The one check of every scalar number an entry point takes (tolerances, ``lam``,
    ``psd``, thresholds, noise levels, bounds): bools and strings are refused, not
    read as 1.0 or parsed; an integer too large for a float (``10**400``) raises
    instead of an OverflowError; NaN (and inf unless ``allow_inf``) is refused.
    ``low``/``high`` bound it (``low_open``/``high_open`` exclude the end).
    ``hint`` is appended to the message (e.g. what the number means); ``expected``
    replaces the generated "a real number >= ..." phrase.
    """
    wanted = expected or "a real number" + (
        f" {_range_text(low, high, low_open, high_open)}" if low is not None or high is not None else ""
    )
    suffix = f" ({hint})" if hint else ""
    if not is_real_number(value):
        raise error(f"{name} must be {wanted}{suffix}, got {describe(value)}")
    try:
        number = float(value)
    except OverflowError:
        raise error(f"{name} is {describe(value)}, too large for a float (> 1.8e308); give {wanted}") from None
    if math.isnan(number) or (math.isinf(number) and not allow_inf):
        raise error(f"{name} must be {wanted} and finite{suffix}, got {number}")
    below = low is not None and (number < low or (low_open and number == low))
    above = high is not None and (number > high or (high_open and number == high))
    if below or above:
        raise error(f"{name} must be {wanted}{suffix}, got {describe(value)}")
    return number


def integer_scalar(
    value: Any,
    name: str,
    error: type[CvxUpdateError],
    *,
    low: int | None = None,
    high: int | None = INT64_MAX,
    hint: str = "",
    expected: str | None = None,
) -> int:
    """Return ``value`` as an int after checking it is a whole number in ``[low, high]``; else raise ``error``.

    The one check of every integer an entry point takes (counts, sizes, seeds,
    indices): ints and whole-number floats pass; bools, fractions, strings, NaN
    and inf do not, and neither does an integer beyond ``high`` (by default the
    largest int64: ``10**400`` raises instead of an OverflowError). The
    comparisons are exact (a uint64 ``2**63 + 5`` is not wrapped to a negative).
    """
    shown_high = None if high == INT64_MAX else high  # the int64 limit goes without saying
    wanted = expected or "an integer" + (
        f" {_range_text(low, shown_high, False, False)}" if low is not None or shown_high is not None else ""
    )
    suffix = f" ({hint})" if hint else ""
    if not is_real_number(value):
        raise error(f"{name} must be {wanted}{suffix}, got {describe(value)}")
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(value) or value != math.floor(value):
            raise error(f"{name} must be {wanted}{suffix}, got {describe(value)}")
    number = int(value)
    if (low is not None and number < low) or (high is not None and number > high):
        raise error(f"{name} must be {wanted}{suffix}, got {describe(value)}")
    return number


def flag(value: Any, name: str, error: type[CvxUpdateError]) -> bool:
    """Return ``value`` if it is True or False (Python or numpy), else raise ``error``.

    The one check of every on/off option: a string such as ``"no"`` (truthy) or
    a number is refused instead of being read by its truth value.
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise error(f"{name} must be True or False, got {describe(value)}")


def optional_flag(value: Any, name: str, error: type[CvxUpdateError]) -> bool | None:
    """:func:`flag` that also passes None (the default "decide for me")."""
    if value is None or isinstance(value, (bool, np.bool_)):
        return None if value is None else bool(value)
    raise error(f"{name} must be True, False or None, got {describe(value)}")


def is_choice(value: Any, choices: Any) -> bool:
    """True when ``value`` is a string among ``choices`` (an array is not compared element-wise)."""
    return isinstance(value, str) and value in choices


def _check_object_entries(raw: np.ndarray, name: str, error: type[CvxUpdateError], fix: str, complex_ok: bool) -> None:
    """Refuse an object array whose entries are not numbers (strings are never parsed)."""
    for position, item in enumerate(raw.flat):
        if isinstance(item, (bool, np.bool_)):
            raise error(f"{name} holds a boolean ({item!r} at flat index {position}); {fix}")
        if isinstance(item, (complex, np.complexfloating)):
            if complex_ok:
                continue
            raise error(f"{name} holds a complex value ({item!r} at flat index {position}); {fix}")
        if not is_real_number(item):
            raise error(
                f"{name} holds {type(item).__name__} {describe(item)} at flat index {position}, not a number; "
                f"{fix} (strings are not parsed)"
            )


def number_array(
    value: Any,
    name: str,
    error: type[CvxUpdateError],
    what: str = "must be an array of real numbers",
    fix: str = "give real numbers",
    *,
    complex_ok: bool = False,
) -> np.ndarray:
    """Return ``value`` as an owned float64 (or, with ``complex_ok``, complex128) array.

    Refuses what a cast would change silently: ragged nesting, strings (also
    inside object arrays and data frames: never parsed), booleans (never 0 and
    1), complex values (unless ``complex_ok``; never cast to their real part)
    and integers too large for a float (never an OverflowError).
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise error(f"{name} {what}: {exc}") from None
    if raw.dtype == object:
        _check_object_entries(raw, name, error, fix, complex_ok)
    elif np.iscomplexobj(raw) and not complex_ok:
        raise error(f"{name} is complex; {fix}")
    if raw.dtype == bool:
        raise error(f"{name} is boolean; {fix}")
    if raw.dtype.kind not in "iufc" and raw.dtype != object:
        raise error(f"{name} {what}, got dtype {raw.dtype}")
    complex_values = np.iscomplexobj(raw) or (
        raw.dtype == object and any(isinstance(item, (complex, np.complexfloating)) for item in raw.flat)
    )
    target = np.complex128 if complex_ok and complex_values else np.float64
    try:
        with warnings.catch_warnings():
            # A complex entry must raise, not be cast to its real part.
            warnings.simplefilter("error", _ComplexWarning)
            return np.array(raw, dtype=target, copy=True)
    except OverflowError:
        raise error(f"{name} holds an integer too large for a float (> 1.8e308); {fix}") from None
    except (TypeError, ValueError, _ComplexWarning) as exc:
        raise error(f"{name} {what}: {exc}") from None


def real_array(
    value: Any,
    name: str,
    error: type[CvxUpdateError],
    what: str = "must be an array of real numbers",
    fix: str = "give real numbers",
) -> np.ndarray:
    """Return ``value`` as an owned float64 array, refusing what a cast would change silently.

    Ragged nesting, strings and other non-numbers raise ``error`` with the
    message ``f"{name} {what}"``; complex values raise instead of losing their
    imaginary part, and booleans raise instead of becoming 0 and 1 (see
    :func:`number_array`).
    """
    return number_array(value, name, error, what, fix)


def check_sparse_dtype(matrix: Any, name: str, error: type[CvxUpdateError], fix: str) -> None:
    """Refuse a sparse matrix of complex, boolean or non-numeric entries (before any cast to float)."""
    dtype = matrix.dtype
    if np.issubdtype(dtype, np.complexfloating):
        raise error(f"{name} is complex; {fix}")
    if dtype.kind == "b" or not np.issubdtype(dtype, np.number):
        raise error(f"{name} has dtype {dtype}; give a matrix of real numbers")


def finite_vector(value: Any, name: str, error: type[CvxUpdateError], length: int | None = None) -> np.ndarray:
    """Return ``value`` as an owned, read-only, finite, real float vector."""
    vector = real_array(value, name, error, "must be a vector of real numbers")
    if vector.ndim == 0:
        vector = vector.reshape(1)
    if vector.ndim != 1:
        raise error(f"{name} must be 1-D, got shape {vector.shape}")
    if length is not None and vector.shape[0] != length:
        raise error(f"{name} has {vector.shape[0]} entries, expected {length}")
    bad = np.flatnonzero(~np.isfinite(vector))
    if bad.size:
        raise error(f"{name} contains NaN or inf at index {bad[0]} (value {vector[bad[0]]})")
    return readonly(vector)


def integer_vector(value: Any, name: str, error: type[CvxUpdateError], *, what: str = "integers") -> np.ndarray:
    """Return ``value`` as an owned (writable) 1-D int64 vector of whole numbers; else raise ``error``.

    The one check of every integer array an entry point takes (DOF indices, node
    ids): ints and whole-number floats pass; booleans, fractions, strings (also
    inside object arrays: never parsed), NaN, inf and integers outside int64 (a
    uint64 ``2**63 + 5``, a Python ``10**400``) raise, never wrap or truncate.
    """
    try:
        array = np.array(value, copy=True)
    except (TypeError, ValueError, OverflowError) as exc:
        raise error(f"{name} must be a list of {what}: {exc}") from None
    if array.ndim == 0:
        array = array.reshape(1)
    if array.ndim != 1:
        raise error(f"{name} must be a 1-D list of {what}, got shape {array.shape}")
    if array.dtype != object and isinstance(value, (list, tuple)) and array.dtype.kind in "iu":
        array = np.array(value, dtype=object)  # [True, 2] would become [1, 2]: look at the entries
    if array.dtype == object:
        items = array.tolist()
        if any(isinstance(item, (bool, np.bool_)) for item in items):
            raise error(f"{name} must hold {what}, not booleans, got {describe(value)}")
        if not all(is_real_number(item) for item in items):
            raise error(f"{name} must hold {what}, got {describe(value)}")
        if all(isinstance(item, (int, np.integer)) for item in items):
            if any(not -INT64_MAX <= int(item) <= INT64_MAX for item in items):
                raise error(f"{name} holds {what} too large to be real: {describe(value)}")
            return np.array([int(item) for item in items], dtype=np.int64)
        try:
            array = np.array(items, dtype=np.float64)
        except OverflowError:
            raise error(f"{name} holds {what} too large to be real: {describe(value)}") from None
    if array.size and (array.dtype == bool or array.dtype.kind not in "iuf"):
        raise error(f"{name} must hold {what}, got {describe(value)}")
    if array.dtype.kind == "f":
        if not np.all(np.isfinite(array)) or np.any(array != np.round(array)):
            raise error(f"{name} must hold whole-number {what}, got {describe(array.tolist())}")
        if array.size and np.abs(array).max() >= 2.0**62:
            raise error(
                f"{name} holds {what} too large to be real: {describe(array[np.abs(array) >= 2.0**62].tolist())}"
            )
    if array.dtype.kind == "u" and array.size and int(array.max()) > INT64_MAX:
        raise error(f"{name} holds {what} too large to be real: {describe(array[array > INT64_MAX].tolist())}")
    return array.astype(np.int64)


def index_vector(
    value: Any,
    name: str,
    error: type[CvxUpdateError],
    *,
    upper: int | None = None,
    unique: bool = True,
    what: str = "DOF",
) -> np.ndarray:
    """Return ``value`` as an owned, read-only 1-D vector of 0-based integer indices.

    Integers, or floats that are whole numbers, are accepted (:func:`integer_vector`);
    booleans, fractions, negative values, values ``>= upper`` and (when ``unique``)
    repeats are not.
    """
    array = integer_vector(value, name, error, what=f"integer {what} indices (0-based)")
    if array.size and array.min() < 0:
        raise error(f"{name} must be non-negative (0-based), got {array[array < 0].tolist()}")
    if upper is not None and array.size and array.max() >= upper:
        outside = array[array >= upper].tolist()
        raise error(f"{name} {outside} out of range: {what}s are 0..{upper - 1}")
    if unique:
        values, counts = np.unique(array, return_counts=True)
        if np.any(counts > 1):
            raise error(f"{name} are repeated: {values[counts > 1].tolist()}")
    return readonly(array)


def index_scalar(value: Any, name: str, error: type[CvxUpdateError], *, upper: int | None = None) -> int:
    """Return ``value`` as a non-negative int below ``upper``; reject bools, fractions, strings."""
    high = INT64_MAX if upper is None else upper - 1
    try:
        return integer_scalar(value, name, error, low=0, high=high)
    except error:
        allowed = "a non-negative integer" if upper is None else f"an integer in 0..{upper - 1}"
        raise error(f"{name} {describe(value)} is not valid: give {allowed}") from None


def operand(value: Any, rows: int, name: str, error: type[CvxUpdateError]) -> np.ndarray:
    """Return ``value`` as a finite real float array with ``rows`` rows (1-D or 2-D), to multiply by."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64:
        array = value  # the common, internal case: no copy, it is only read
    else:
        array = real_array(value, name, error, f"must be a real ({rows}, k) array")
    if array.ndim not in (1, 2) or array.shape[0] != rows:
        raise error(f"{name} has shape {array.shape}; expected {rows} rows")
    if not np.all(np.isfinite(array)):
        raise error(f"{name} contains NaN or inf (if the inputs are finite, they are too large: rescale them)")
    return array


def readonly(array: np.ndarray) -> np.ndarray:
    """Mark an array this package owns as read-only and return it."""
    array.setflags(write=False)
    return array
