"""Test-analysis correlation: MAC, mode pairing, orthogonality, orthogonalization.

The questions a modal survey raises before any update: which measured mode is
which analytical mode (:func:`mac`, :func:`pair_modes`), how good the measured
modes are (:func:`orthogonality`), how to make them mass-orthonormal
(:func:`orthogonalize`, the paper's Eq. 25) and how far the model's frequencies
are from the test's (:func:`compare_frequencies`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.sparse as sp

from ._checks import readonly
from .errors import DataError, ModelError
from .modal import ModalData, normal_modes
from .model import ParameterizedModel, require_model

__all__ = [
    "FrequencyComparison",
    "ModePairing",
    "Orthogonality",
    "compare_frequencies",
    "mac",
    "mass_normalize",
    "modal_scale_factor",
    "orthogonality",
    "orthogonalize",
    "pair_modes",
]

#: Kabe's acceptance check on measured modes: the largest off-diagonal term of
#: the normalized generalized mass matrix should stay below this (the paper's
#: simulated modes are built to it).
ORTHOGONALITY_LIMIT = 0.1

#: Default MAC below which a measured and an analytical mode are not paired.
PAIRING_THRESHOLD = 0.7

ORTHOGONALIZATION_METHODS = ("symmetric", "baruch", "gram-schmidt")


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
    a = _shapes(phi_a, "phi_a")
    b = _shapes(phi_b, "phi_b")
    if a.shape[0] != b.shape[0]:
        raise DataError(f"phi_a has {a.shape[0]} rows and phi_b has {b.shape[0]}; MAC compares shapes at the same DOFs")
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
    ref = _shapes(phi_ref, "phi_ref")
    other = _shapes(phi, "phi")
    if ref.shape != other.shape:
        raise DataError(f"phi_ref has shape {ref.shape} and phi {other.shape}; give paired modes column by column")
    return np.einsum("ij,ij->j", other.conj(), ref) / np.einsum("ij,ij->j", other.conj(), other)


def mass_normalize(shapes: Any, mass: Any) -> np.ndarray:
    """Scale each mode so that ``phi_j^T M phi_j = 1``, keeping its sign.

    Parameters
    ----------
    shapes : (n, m) array_like
        Real mode shapes at the DOFs of ``mass``.
    mass : (n, n) array_like or sparse matrix
        The mass matrix at those DOFs (the full one, or a reduced one).

    Returns
    -------
    (n, m) numpy.ndarray
        A new array; the input is not modified.

    Raises
    ------
    DataError
        If the shapes do not fit ``mass``, or a mode has no positive modal mass.
    """
    phi = _real_shapes(shapes, "shapes")
    weight = _mass(mass, phi.shape[0])
    modal_mass = np.einsum("ij,ij->j", phi, weight @ phi)
    bad = np.flatnonzero(~(modal_mass > 0))
    if bad.size:
        raise DataError(f"mode {bad[0]} has modal mass {modal_mass[bad[0]]:.3g}; it cannot be mass-normalized")
    return phi / np.sqrt(modal_mass)


@dataclass(frozen=True, eq=False)
class Orthogonality:
    """The generalized mass matrix of a set of modes and how far it is from diagonal.

    Attributes
    ----------
    generalized_mass : (m, m) numpy.ndarray
        ``Phi^T M Phi``.
    normalized : (m, m) numpy.ndarray
        ``G_ij / sqrt(G_ii G_jj)``: ones on the diagonal.
    max_off_diagonal : float
        The largest ``|normalized_ij|``, ``i != j`` (0 for one mode).
    limit : float
        The acceptance limit the check used.
    """

    generalized_mass: np.ndarray
    normalized: np.ndarray
    max_off_diagonal: float
    limit: float

    @property
    def acceptable(self) -> bool:
        """True when ``max_off_diagonal <= limit`` (the paper's 0.1 by default)."""
        return self.max_off_diagonal <= self.limit


def orthogonality(shapes: Any, mass: Any, *, limit: float = ORTHOGONALITY_LIMIT) -> Orthogonality:
    """The orthogonality check of measured modes: ``Phi^T M Phi`` and its largest off-diagonal term.

    The paper's acceptance check: the method works "as long as the off-diagonal
    terms of the generalized mass matrix remain small compared to the diagonal
    terms"; Kabe's simulated modes keep them below 0.1.

    Parameters
    ----------
    shapes : (n, m) array_like or ModalData
        Mode shapes at the DOFs of ``mass``.
    mass : (n, n) array_like or sparse matrix
        The mass matrix at those DOFs (for measured modes at test DOFs, a
        reduced mass matrix, e.g. ``cu.guyan(model, dofs).mass``).
    limit : float, default 0.1
        The acceptance limit reported by :attr:`Orthogonality.acceptable`.

    Returns
    -------
    Orthogonality

    Raises
    ------
    DataError
        If the shapes do not fit ``mass``, or a mode has no positive modal mass.

    Examples
    --------
    >>> import cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> check = cu.orthogonality(problem.simulated, problem.model.mass)
    >>> round(check.max_off_diagonal, 3), check.acceptable
    (0.069, True)
    """
    phi = _real_shapes(shapes, "shapes")
    weight = _mass(mass, phi.shape[0])
    generalized = phi.T @ (weight @ phi)
    generalized = (generalized + generalized.T) / 2
    diagonal = np.diag(generalized)
    bad = np.flatnonzero(~(diagonal > 0))
    if bad.size:
        raise DataError(f"mode {bad[0]} has modal mass {diagonal[bad[0]]:.3g}; check the shapes and the mass matrix")
    scale = np.sqrt(diagonal)
    normalized = generalized / np.outer(scale, scale)
    off = np.abs(normalized - np.diag(np.diag(normalized)))
    return Orthogonality(
        generalized_mass=readonly(generalized),
        normalized=readonly(normalized),
        max_off_diagonal=float(off.max()) if off.size > 1 else 0.0,
        limit=float(limit),
    )


def orthogonalize(shapes: Any, mass: Any, method: str = "symmetric") -> np.ndarray:
    """Make measured modes mass-orthonormal, ``Phi_c^T M Phi_c = I``.

    Parameters
    ----------
    shapes : (n, m) array_like or ModalData
        Linearly independent mode shapes at the DOFs of ``mass``.
    mass : (n, n) array_like or sparse matrix
        Positive definite on the span of the shapes.
    method : {"symmetric", "baruch", "gram-schmidt"}, default "symmetric"
        - ``"symmetric"``: the paper's Eq. (25), Targoff's symmetric
          orthogonalization ``Phi_c = Phi (Phi^T M Phi)^(-1/2)``.
        - ``"baruch"``: Baruch and Bar-Itzhack's optimal weighted
          orthogonalization (AIAA J. 16, 1978): the mass-orthonormal set closest
          to ``Phi`` in ``||N (Phi_c - Phi)||_F`` with ``N^T N = M``, computed as
          ``N^-1 U V^T`` from the SVD ``N Phi = U S V^T`` (a polar
          decomposition). In exact arithmetic this is the same set as Eq. (25),
          which is what makes Eq. (25) optimal; the SVD route is the stabler one.
        - ``"gram-schmidt"``: mass-weighted modified Gram-Schmidt in mode
          order; keeps the first mode's shape, changes later ones more.

    Returns
    -------
    (n, m) numpy.ndarray
        A new array.

    Raises
    ------
    DataError
        If the method is unknown, the shapes do not fit ``mass``, or they are
        linearly dependent in the mass inner product.

    Examples
    --------
    >>> import numpy as np, cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> phi = cu.orthogonalize(problem.simulated, problem.model.mass)
    >>> bool(np.allclose(phi.T @ problem.model.mass @ phi, np.eye(2)))
    True
    """
    if method not in ORTHOGONALIZATION_METHODS:
        raise DataError(f"unknown orthogonalization method {method!r}; choose one of {list(ORTHOGONALIZATION_METHODS)}")
    phi = _real_shapes(shapes, "shapes")
    weight = _mass(mass, phi.shape[0])
    check = orthogonality(phi, weight)
    eigenvalues = scipy.linalg.eigvalsh(check.normalized)
    if eigenvalues[0] <= 1e-12 * eigenvalues[-1]:
        raise DataError(
            "the shapes are linearly dependent in the mass inner product (Phi^T M Phi is singular); "
            "drop the repeated mode before orthogonalizing"
        )
    if method == "symmetric":
        values, vectors = scipy.linalg.eigh(check.generalized_mass)
        return phi @ (vectors / np.sqrt(values)) @ vectors.T
    if method == "baruch":
        dense = weight.toarray()
        try:
            factor = scipy.linalg.cholesky(dense, lower=False)  # M = N^T N with N upper triangular
        except np.linalg.LinAlgError:
            raise DataError("mass is not positive definite; the 'baruch' method needs M = N^T N") from None
        u, _, vt = scipy.linalg.svd(factor @ phi, full_matrices=False)
        return scipy.linalg.solve_triangular(factor, u @ vt, lower=False)
    basis = phi.copy()
    for j in range(basis.shape[1]):
        for k in range(j):
            basis[:, j] -= (basis[:, k] @ (weight @ basis[:, j])) * basis[:, k]
        basis[:, j] /= np.sqrt(basis[:, j] @ (weight @ basis[:, j]))
    return basis


@dataclass(frozen=True, eq=False)
class ModePairing:
    """Measured modes paired one-to-one with analytical modes by MAC.

    Attributes
    ----------
    pairs : (k, 2) numpy.ndarray of int
        ``(measured, analytical)`` mode indices (0-based), in measured order.
    mac : (k,) numpy.ndarray
        The MAC of each pair.
    frequency_error : (k,) numpy.ndarray or None
        ``100 (f_analytical - f_measured) / f_measured`` per pair, in percent,
        when both sets carry eigenvalues.
    matrix : (m_measured, m_analytical) numpy.ndarray
        The full MAC matrix.
    unpaired_measured, unpaired_analytical : tuple of int
        Modes left without a partner (below the threshold, or none left).
    warnings : tuple of str
        Unpaired modes, and measured modes whose best analytical match is also
        the best match of another measured mode ("doubly claimed").
    threshold : float
    """

    pairs: np.ndarray
    mac: np.ndarray
    frequency_error: np.ndarray | None
    matrix: np.ndarray
    unpaired_measured: tuple[int, ...]
    unpaired_analytical: tuple[int, ...]
    warnings: tuple[str, ...]
    threshold: float

    @property
    def measured(self) -> np.ndarray:
        """The paired measured modes."""
        return self.pairs[:, 0]

    @property
    def analytical(self) -> np.ndarray:
        """The analytical partner of each paired measured mode."""
        return self.pairs[:, 1]

    def __repr__(self) -> str:
        return (
            f"ModePairing(pairs={self.pairs.tolist()}, mac={np.array2string(self.mac, precision=3)}, "
            f"unpaired_measured={list(self.unpaired_measured)}, warnings={len(self.warnings)})"
        )


def pair_modes(measured: Any, analytical: Any, *, threshold: float = PAIRING_THRESHOLD) -> ModePairing:
    """Pair measured with analytical modes, one-to-one, by largest total MAC.

    The assignment maximizes the sum of the paired MAC values (the Hungarian
    algorithm, ``scipy.optimize.linear_sum_assignment``); pairs whose MAC is
    below ``threshold`` are dropped. Nothing is printed: problems are reported
    in :attr:`ModePairing.warnings`.

    Parameters
    ----------
    measured : ModalData or (r, m) array_like
        The measured modes (at test DOFs when a ModalData has ``dofs``).
    analytical : ModalData, ParameterizedModel or (n, k) array_like
        The analytical modes. A ModalData with every DOF is compared at the
        measured DOFs; a model is solved for its modes (all of them, or twice
        the measured number plus four for large models).
    threshold : float, default 0.7
        Minimum MAC of a pair, in [0, 1].

    Returns
    -------
    ModePairing

    Raises
    ------
    DataError
        If the threshold is not in [0, 1] or the two sets cannot be compared at
        the same DOFs.

    Examples
    --------
    >>> import cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> exact = problem.exact_modes(3)
    >>> shuffled = exact.select([2, 0, 1])
    >>> cu.pair_modes(shuffled, exact).pairs.tolist()
    [[0, 2], [1, 0], [2, 1]]
    """
    if not (isinstance(threshold, (int, float, np.floating, np.integer)) and 0.0 <= float(threshold) <= 1.0):
        raise DataError(f"threshold must be a number in [0, 1], got {threshold!r}")
    measured_shapes, measured_values, dofs = _modes_of(measured, "measured")
    if isinstance(analytical, ParameterizedModel):
        count = None if analytical.n_dof <= 2000 else min(analytical.n_dof - 1, 2 * measured_shapes.shape[1] + 4)
        analytical = normal_modes(analytical, n_modes=count)
    analytical_shapes, analytical_values, analytical_dofs = _modes_of(analytical, "analytical")
    analytical_shapes = _at_dofs(analytical_shapes, analytical_dofs, dofs, measured_shapes.shape[0])
    matrix = mac(measured_shapes, analytical_shapes)
    rows, cols = scipy.optimize.linear_sum_assignment(matrix, maximize=True)
    keep = matrix[rows, cols] >= threshold
    rows, cols = rows[keep], cols[keep]
    order = np.argsort(rows)
    pairs = np.column_stack([rows[order], cols[order]]).astype(np.int64).reshape(-1, 2)
    values = matrix[pairs[:, 0], pairs[:, 1]]
    error = None
    if measured_values is not None and analytical_values is not None:
        f_measured = np.sqrt(measured_values[pairs[:, 0]])
        f_analytical = np.sqrt(analytical_values[pairs[:, 1]])
        error = readonly(100.0 * (f_analytical - f_measured) / f_measured)
    unpaired_measured = tuple(int(i) for i in sorted(set(range(matrix.shape[0])) - set(pairs[:, 0].tolist())))
    unpaired_analytical = tuple(int(j) for j in sorted(set(range(matrix.shape[1])) - set(pairs[:, 1].tolist())))
    notes = []
    if unpaired_measured:
        notes.append(f"measured modes {list(unpaired_measured)} have no analytical partner with MAC >= {threshold:g}")
    best = np.argmax(matrix, axis=1)
    for j in np.unique(best):
        claimants = np.flatnonzero(best == j)
        if claimants.size > 1:
            notes.append(
                f"measured modes {claimants.tolist()} all match analytical mode {int(j)} best "
                f"(MAC {np.array2string(matrix[claimants, j], precision=3)}); the pairing is ambiguous"
            )
    return ModePairing(
        pairs=readonly(pairs),
        mac=readonly(values),
        frequency_error=error,
        matrix=readonly(matrix),
        unpaired_measured=unpaired_measured,
        unpaired_analytical=unpaired_analytical,
        warnings=tuple(notes),
        threshold=float(threshold),
    )


@dataclass(frozen=True, eq=False)
class FrequencyComparison:
    """Measured against model frequencies of paired modes, for reports.

    Attributes
    ----------
    pairing : ModePairing
    measured_hz, model_hz : (k,) numpy.ndarray
        The frequencies of the pairs, in Hz.
    """

    pairing: ModePairing
    measured_hz: np.ndarray
    model_hz: np.ndarray

    @property
    def error_percent(self) -> np.ndarray:
        """``100 (f_model - f_measured) / f_measured`` per pair."""
        return 100.0 * (self.model_hz - self.measured_hz) / self.measured_hz

    def rows(self) -> list[dict[str, float | int]]:
        """One dict per pair: measured and model mode (1-based), frequencies, error, MAC."""
        return [
            {
                "test mode": int(i) + 1,
                "model mode": int(j) + 1,
                "test Hz": float(f_t),
                "model Hz": float(f_m),
                "error %": float(e),
                "MAC": float(value),
            }
            for (i, j), f_t, f_m, e, value in zip(
                self.pairing.pairs, self.measured_hz, self.model_hz, self.error_percent, self.pairing.mac, strict=True
            )
        ]

    def format(self) -> str:
        """A plain-text table (what a report prints)."""
        lines = [f"{'test':>5}{'model':>6}{'test Hz':>12}{'model Hz':>12}{'error %':>9}{'MAC':>7}"]
        for row in self.rows():
            lines.append(
                f"{row['test mode']:>5}{row['model mode']:>6}{row['test Hz']:>12.5g}{row['model Hz']:>12.5g}"
                f"{row['error %']:>9.2f}{row['MAC']:>7.3f}"
            )
        lines += [f"note: {text}" for text in self.pairing.warnings]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.format()


def compare_frequencies(
    model: ParameterizedModel, data: ModalData, *, theta: Any = None, threshold: float = PAIRING_THRESHOLD
) -> FrequencyComparison:
    """Pair the model's modes with the measured ones by MAC and compare their frequencies.

    Parameters
    ----------
    model : ParameterizedModel
        E.g. the analytical model, or ``res.model`` after an update.
    data : ModalData
        The measured modes.
    theta : (p,) array_like, optional
        Group values; the model's nominal ones when None.
    threshold : float, default 0.7
        As in :func:`pair_modes`.

    Returns
    -------
    FrequencyComparison

    Examples
    --------
    >>> import cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> table = cu.compare_frequencies(problem.model, problem.exact_modes(2))
    >>> print(table)
     test model     test Hz    model Hz  error %    MAC
        1     1      4.8805      3.9422   -19.23  0.757
        2     3      5.0469      6.1714    22.28  0.948
    """
    model = require_model(model)
    if not isinstance(data, ModalData):
        raise DataError(f"data must be a ModalData, got {type(data).__name__}")
    count = None if model.n_dof <= 2000 else min(model.n_dof - 1, 2 * data.n_modes + 4)
    modes = normal_modes(model, theta, n_modes=count)
    pairing = pair_modes(data, modes, threshold=threshold)
    return FrequencyComparison(
        pairing=pairing,
        measured_hz=readonly(data.frequencies_hz[pairing.measured]),
        model_hz=readonly(modes.frequencies_hz[pairing.analytical]),
    )


def _shapes(value: Any, name: str) -> np.ndarray:
    if isinstance(value, ModalData):
        return np.array(value.shapes)
    try:
        raw = np.asarray(value)
        if raw.dtype == bool or raw.dtype.kind in "USV":  # never parse strings or cast booleans to shapes
            raise TypeError(f"got dtype {raw.dtype}")
        array = np.array(raw, dtype=np.complex128 if np.iscomplexobj(raw) else np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise DataError(f"{name} must be an (n, m) array of mode shapes: {exc}") from None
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


def _real_shapes(value: Any, name: str) -> np.ndarray:
    array = _shapes(value, name)
    if np.iscomplexobj(array):
        raise DataError(f"{name} are complex; mass orthogonality needs real (normal) modes")
    return array


def _mass(mass: Any, size: int) -> sp.csr_array:
    from ._checks import square_sparse

    try:
        weight = square_sparse(mass, "mass", ModelError)
    except ModelError as exc:
        raise DataError(str(exc)) from None
    if weight.shape[0] != size:
        raise DataError(
            f"mass is {weight.shape[0]} x {weight.shape[0]} but the shapes have {size} rows; "
            "give the mass matrix at the DOFs of the shapes (a reduced one for test DOFs)"
        )
    return weight


def _modes_of(value: Any, name: str) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    if isinstance(value, ModalData):
        return np.array(value.shapes), np.array(value.eigenvalues), value.dofs
    return _shapes(value, name), None, None


def _at_dofs(shapes: np.ndarray, own: np.ndarray | None, wanted: np.ndarray | None, rows: int) -> np.ndarray:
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
