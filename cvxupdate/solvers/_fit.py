"""The scaled, weighted least-squares problem that every solve path receives."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .regularization import Regularization


@dataclass(frozen=True, eq=False)
class Fit:
    """The scaled, weighted problem ``min ||A z - b||^2 + lam P(z)`` with bounds on ``theta``."""

    matrix: np.ndarray
    rhs: np.ndarray
    norms: np.ndarray
    theta0: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    regular: Regularization | None
    lam: float
    names: tuple[str, ...]

    @property
    def penalty(self) -> str | None:
        return None if self.regular is None else self.regular.kind
