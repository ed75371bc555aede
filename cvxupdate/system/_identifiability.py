"""Identifiability diagnosis: which group values the measured modes can determine.

Before a solve, the stacked system ``L s = r`` (Eq. 18-20), or the Jacobian of
the modal dynamic residual, is examined: the counting condition ``q >= p``
(Eq. 21), the groups that do not act on the data at all, and the singular
values of the column-scaled matrix. The null-space directions of a
rank-deficient matrix are split into independent blocks and named by group,
e.g. two springs in series between two measured DOFs under Guyan reduction,
whose static condensation depends on their series stiffness alone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._defaults import INFLUENCE_RTOL, NULL_PARTICIPATION, RANK_RTOL
from .._linalg._checks import flag, readonly
from .._linalg._scaling import column_norms, vector_norm
from ..errors import IdentifiabilityError

__all__ = ["Identifiability", "diagnose_matrix", "influence"]


#: How the examined matrices are named in messages.
SUBJECTS = {
    "L": "L",
    "J": "the dynamic-residual Jacobian J",
    "S": "the sensitivity matrix",
    "E": "the eigenvalue-sensitivity matrix",
    "F": "the noise-weighted output-error Jacobian (the Fisher information's factor)",
}


@dataclass(frozen=True, eq=False)
class Identifiability:
    """What the data can determine, from the matrix whose columns are the groups' effects.

    Attributes
    ----------
    rank : int
        Numerical rank of the column-scaled matrix (groups below round-off excluded).
    n_parameters : int
        ``p``.
    n_equations : int
        Rows of the matrix; independent ones are at most ``r * m`` (Eq. 21).
    singular_values : (min(q, p),) numpy.ndarray
        Singular values of the column-scaled matrix, largest first (zero for
        the columns of groups below round-off).
    condition_number : float
        ``singular_values[0] / singular_values[-1]``; inf when rank-deficient.
    unidentifiable : list of tuple of str
        Group-name combinations the data cannot separate: each tuple is an
        independent block of the null space (a group alone: it does not act
        on the data). Empty when every group is identifiable.
    directions : tuple of numpy.ndarray
        For each combination, a ``(k, p)`` array of ``k`` independent changes
        of ``theta`` that leave the equations unchanged.
    silent : tuple of str
        Groups whose influence on the equations is below ``INFLUENCE_RTOL``.
    names : tuple of str
        The group names.
    subject : str
        The matrix examined: ``"L"`` (the stacked system) or ``"J"`` (the
        Jacobian of the dynamic residual).
    n_test_dofs, n_modes : int
        ``r`` and ``m`` of the data.
    """

    rank: int
    n_parameters: int
    n_equations: int
    singular_values: np.ndarray
    condition_number: float
    unidentifiable: list[tuple[str, ...]]
    directions: tuple[np.ndarray, ...]
    silent: tuple[str, ...]
    names: tuple[str, ...]
    subject: str
    n_test_dofs: int
    n_modes: int

    @property
    def identifiable(self) -> bool:
        """True when every group value is determined by the data."""
        return not self.unidentifiable

    def explain(self) -> str:
        """Say what the data cannot determine and what would fix it (empty when identifiable)."""
        p, r, m = self.n_parameters, self.n_test_dofs, self.n_modes
        if self.identifiable:
            return ""
        if r * m < p:
            need_modes = math.ceil(p / r)
            need_dofs = math.ceil(p / m)
            return (
                f"q = r*m = {r}*{m} = {r * m} equations for p = {p} parameters: Eq. (21) needs q >= p; "
                f"measure at least {need_modes - m} more mode(s) (m >= {need_modes}) "
                f"or use at least {need_dofs} test DOFs"
            )
        subject = SUBJECTS.get(self.subject, self.subject)
        if self.silent:
            return (
                f"groups {list(self.silent)} do not act on the measured modes at the test DOFs "
                f"(their columns of {subject} are zero or below round-off, relative influence <= "
                f"{INFLUENCE_RTOL:g}); measure DOFs that these groups strain, or fix the groups"
            )
        blocks = [
            _describe(combination, directions, self.names, self.subject)
            for combination, directions in zip(self.unidentifiable, self.directions, strict=True)
        ]
        return (
            f"{subject} has rank {self.rank} < {p} parameters: the data cannot separate "
            + "; ".join(blocks)
            + ". Add modes or test DOFs that tell these groups apart, or merge or fix them"
        )

    def require(self, *, allow_rank_deficient: bool = False) -> Identifiability:
        """Return self, or raise when some group is not identifiable.

        Parameters
        ----------
        allow_rank_deficient : bool, default False
            True when the solve regularizes (or otherwise picks one solution of
            a rank-deficient problem): then nothing is raised.

        Raises
        ------
        IdentifiabilityError
            With :meth:`explain`, unless ``allow_rank_deficient``.
        """
        if not (flag(allow_rank_deficient, "allow_rank_deficient", IdentifiabilityError) or self.identifiable):
            raise IdentifiabilityError(self.explain())
        return self

    def __repr__(self) -> str:
        return (
            f"Identifiability(rank={self.rank}, n_parameters={self.n_parameters}, "
            f"condition_number={self.condition_number:.4g}, unidentifiable={self.unidentifiable})"
        )


def influence(matrix: np.ndarray, nominal: np.ndarray) -> np.ndarray:
    """Relative effect of each group on the equations: ``|theta0_j| ||L_j|| / ||L diag(theta0)||``.

    A group at or below ``INFLUENCE_RTOL`` changes the equations less than
    round-off or measurement error can: the diagnosis counts it as silent.
    Groups with a zero nominal value are measured by ``||L_j||`` alone.
    """
    weights = np.where(nominal != 0, np.abs(nominal), 1.0)
    effects = column_norms(matrix) * weights
    total = vector_norm(effects)
    return effects / total if total > 0 else effects


def diagnose_matrix(
    matrix: np.ndarray,
    nominal: np.ndarray,
    names: Sequence[str],
    *,
    n_test_dofs: int,
    n_modes: int,
    subject: str = "L",
) -> Identifiability:
    """Diagnose a matrix whose column ``j`` is the effect of group ``j`` on the equations.

    Parameters
    ----------
    matrix : (q, p) numpy.ndarray
        ``L`` (Eq. 19) or a Jacobian with respect to ``theta``.
    nominal : (p,) numpy.ndarray
        ``theta0``: scales the columns' influence (``|theta0_j| ||L_j||``; 1 for zero values).
    names : sequence of str
    n_test_dofs, n_modes : int
        ``r`` and ``m``, for the counting condition (Eq. 21).
    subject : {"L", "J"}
        Which matrix it is, for the messages.

    Returns
    -------
    Identifiability
    """
    names = tuple(names)
    q, p = matrix.shape
    norms = column_norms(matrix)
    silent = influence(matrix, nominal) <= INFLUENCE_RTOL
    scaled = np.where(silent, 0.0, matrix / np.where(norms > 0, norms, 1.0))
    # The singular values alone decide the rank; the right singular vectors (the null space) are
    # computed only when it is deficient. vt must span R^p: the full factorization when q < p,
    # else the thin one (never a q x q U).
    values = np.linalg.svd(scaled, compute_uv=False)
    largest = values[0] if values.size and values[0] > 0 else 1.0
    rank = int(np.sum(values > RANK_RTOL * largest))
    if rank < p:
        _, values, vt = np.linalg.svd(scaled, full_matrices=q < p)
        rank = int(np.sum(values > RANK_RTOL * largest))
        null = vt[rank:].T  # (p, p - rank), orthonormal, column-scaled coordinates
    else:
        null = np.zeros((p, 0))
    combinations: list[tuple[str, ...]] = []
    directions: list[np.ndarray] = []
    for block in _null_blocks(null):
        basis = null[block]
        # The null space splits into subspaces on disjoint blocks; this block's dimension is
        # the trace of its part of the projector, and its directions span that part's range.
        k = max(1, round(float(np.sum(basis**2))))
        full = np.zeros((k, p))
        full[:, block] = np.linalg.svd(basis, full_matrices=False)[0][:, :k].T
        directions.append(readonly(full / np.where(norms > 0, norms, 1.0)))
        combinations.append(tuple(names[j] for j in block))
    condition = float(values[0] / values[-1]) if rank == p and values[-1] > 0 else math.inf
    return Identifiability(
        rank=rank,
        n_parameters=p,
        n_equations=q,
        singular_values=readonly(values[: min(q, p)].copy()),
        condition_number=condition,
        unidentifiable=combinations,
        directions=tuple(directions),
        silent=tuple(names[j] for j in np.flatnonzero(silent)),
        names=names,
        subject=subject,
        n_test_dofs=n_test_dofs,
        n_modes=n_modes,
    )


def _null_blocks(null: np.ndarray) -> list[list[int]]:
    """Split the groups of a null-space basis into the finest independent blocks.

    Two groups share a block when the orthogonal projector onto the null space
    couples them; the connected components of that coupling are the finest
    split of the null space into subspaces supported on disjoint groups.
    """
    if null.shape[1] == 0:
        return []
    involved = np.flatnonzero(np.linalg.norm(null, axis=1) > NULL_PARTICIPATION)
    coupling = np.abs(null[involved] @ null[involved].T) > NULL_PARTICIPATION**2
    blocks: list[list[int]] = []
    unseen = set(range(involved.size))
    while unseen:
        stack = [min(unseen)]
        unseen.discard(stack[0])
        component = []
        while stack:
            i = stack.pop()
            component.append(i)
            for j in np.flatnonzero(coupling[i]):
                if int(j) in unseen:
                    unseen.discard(int(j))
                    stack.append(int(j))
        blocks.append(sorted(int(involved[i]) for i in component))
    return sorted(blocks)


def _describe(combination: tuple[str, ...], directions: np.ndarray, names: tuple[str, ...], subject: str) -> str:
    if directions.shape[0] > 1:
        count = directions.shape[0]
        return f"groups {list(combination)} ({count} independent changes among them leave {subject} s unchanged)"
    direction = directions[0] / np.abs(directions[0]).max()
    terms = " ".join(f"{value:+.3g}*{names[j]}" for j, value in enumerate(direction) if abs(value) > 1e-3)
    return f"groups {list(combination)} (the change {terms} leaves {subject} s unchanged)"
