"""Iteratively regularized Gauss-Newton: each step pulled toward a prior center by a weight that decays.

Where the Gauss-Newton step of a nonlinear least-squares problem ``min ||e(theta)||^2``
is far larger than the region in which the linearization holds (weakly determined
directions of a problem with many parameters), a trust region or a line search
only shortens it, and the iterates can follow a long curved valley for dozens of
steps. The iteratively regularized Gauss-Newton method (Bakushinskii 1992; see
Kaltenbacher, Neubauer and Scherzer, *Iterative Regularization Methods for Nonlinear
Ill-Posed Problems*, 2008) instead takes step ``k`` from

    min_d ||e + J d||^2 + alpha_k ||(theta + d - center) / scale||^2,

which holds the weakly determined directions near ``center`` while the well
determined ones are fitted, and releases them as ``alpha_k = alpha_0 q^k`` falls.
Once ``alpha_k`` is negligible the steps are plain Gauss-Newton steps: with exact
data the iteration still ends at the unregularized minimizer, not at a biased one.

:class:`IterativeRegularization` carries ``center``, ``scale`` and ``alpha_k`` and
augments a Gauss-Newton state ``(e, J, ...)`` with the prior's rows, so that any
Gauss-Newton loop that minimizes ``||e||^2`` minimizes the Tikhonov functional at
``alpha_k`` instead (its backtracking then judges a step by that functional, along
which the regularized step is a descent direction).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._gauss_newton import least_squares, square_problem

__all__ = ["IterativeRegularization"]


@dataclass(frozen=True)
class IterativeRegularization:
    """The prior term of one iteratively regularized Gauss-Newton step.

    Attributes
    ----------
    center : (p,) numpy.ndarray
        The values the weakly determined directions are held near (the nominal ones).
    scale : (p,) numpy.ndarray
        Positive units of each parameter (the prior term is ``||(theta - center) / scale||^2``).
    weight : float
        ``alpha_k``, in units of ``||J diag(scale)||_2^2`` at the first step (``relative``).
    reference : float
        ``||J diag(scale)||_2^2`` at the first step: ``weight`` is ``relative * reference``.
    decay : float
        ``q``: the factor by which the weight falls after each step.
    floor : float
        Below ``floor * reference`` the weight is dropped (:meth:`decayed` returns None).
    release : float
        Where the plain Gauss-Newton step moves no value by more than ``release`` times its scale the
        prior is no longer needed (:meth:`released`): the weight's tail would only slow the last steps
        to one digit each.
    """

    center: np.ndarray
    scale: np.ndarray
    weight: float
    reference: float
    decay: float
    floor: float
    release: float = 0.0

    @classmethod
    def start(
        cls,
        jacobian: np.ndarray,
        errors: np.ndarray,
        theta: np.ndarray,
        center: np.ndarray,
        *,
        max_step: float,
        decay: float,
        floor: float,
        release: float = 0.0,
    ) -> IterativeRegularization | None:
        """The first weight: one that keeps the step within ``max_step`` of each value's scale.

        None where the plain Gauss-Newton step already moves no value by more than
        ``max_step`` times its scale (``|center|``, or the largest ``|center|``, at
        least 1, where one is zero): there the linearization is trusted and no prior
        is needed. The weight is found by bisection on its logarithm between
        ``floor`` and 100 (relative), from the singular value decomposition of the
        scaled Jacobian (one decomposition for every trial); where the largest step
        falls monotonically with the weight (a start at the center: the step's norm
        does) it is the smallest such weight to 0.1 % of a decade.
        """
        magnitude = np.abs(np.asarray(center, dtype=float))
        scale = np.where(magnitude > 0, magnitude, max(float(magnitude.max()), 1.0))
        # The decomposition of the square problem a tall one reduces to (the same singular values and right
        # vectors; its Q^T (-e) in place of -e): 0.32 s for 0.51 on a 3,000 x 1,000 Jacobian.
        scaled, rhs = square_problem(jacobian * scale, -errors)
        u, singular, vt = np.linalg.svd(scaled, full_matrices=False)
        if singular.size == 0 or singular[0] == 0:
            return None
        projected = u.T @ rhs
        distance = (theta - center) / scale
        offset = vt @ distance
        # Outside the rows of vt (more parameters than residuals) any weight pulls the step fully to the center.
        outside = -(distance - vt.T @ offset)
        reference = float(singular[0] ** 2)

        def largest_step(relative: float) -> float:
            alpha = relative * reference
            step = vt.T @ ((singular * projected - alpha * offset) / (singular**2 + alpha))
            return float(np.abs(step + outside if alpha > 0 else step).max())

        if largest_step(0.0) <= max_step:
            return None
        low, high = np.log10(floor), 2.0
        if largest_step(10.0**high) > max_step:
            low = high  # even a strong pull leaves a long step (a start far from the center): take the strongest
        for _ in range(60):
            if high - low < 1e-3:
                break
            middle = 0.5 * (low + high)
            if largest_step(10.0**middle) <= max_step:
                high = middle
            else:
                low = middle
        return cls(np.asarray(center, dtype=float), scale, 10.0**high * reference, reference, decay, floor, release)

    @property
    def relative(self) -> float:
        """The weight over ``||J diag(scale)||_2^2`` at the first step."""
        return self.weight / self.reference

    def decayed(self) -> IterativeRegularization | None:
        """The prior of the next step (the weight times ``decay``); None once it falls below ``floor``."""
        weight = self.weight * self.decay
        if weight < self.floor * self.reference:
            return None
        return IterativeRegularization(
            self.center, self.scale, weight, self.reference, self.decay, self.floor, self.release
        )

    def released(self, jacobian: np.ndarray, errors: np.ndarray, theta: np.ndarray) -> bool:
        """Whether the plain (unbounded) Gauss-Newton step from ``theta`` moves no value by more than
        ``release`` times its scale."""
        # lstsq's cutoff on the whole matrix (eps max(q, p)), where the triangle is not solved by back substitution.
        step = least_squares(jacobian * self.scale, -errors, rcond=np.finfo(float).eps * max(jacobian.shape))[2]
        return bool(np.abs(step).max() <= self.release)

    def augment(self, theta: np.ndarray, state: tuple) -> tuple:
        """``state = (e, J, *rest)`` with the prior's rows below ``e`` and ``J`` (a ``J`` of None stays None)."""
        errors, jacobian, *rest = state
        root = np.sqrt(self.weight)
        prior_rows = root * (theta - self.center) / self.scale
        if jacobian is None:
            return (np.concatenate([errors, prior_rows]), None, *rest)
        return (np.concatenate([errors, prior_rows]), np.vstack([jacobian, np.diag(root / self.scale)]), *rest)

    def strip(self, state: tuple) -> tuple:
        """The state without the prior's rows (the inverse of :meth:`augment`)."""
        errors, jacobian, *rest = state
        p = self.center.size
        return (errors[:-p], None if jacobian is None else jacobian[:-p], *rest)
