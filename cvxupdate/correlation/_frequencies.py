"""Natural frequencies of a model against measured ones."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._defaults import DENSE_EIGEN_LIMIT, PAIRING_THRESHOLD
from .._linalg._checks import readonly
from ..errors import DataError
from ..modal._modal_data import ModalData
from ..modal._normal_modes import normal_modes
from ..model._parameterized import ParameterizedModel, require_model
from ._pairing import ModePairing, pair_modes

__all__ = ["FrequencyComparison", "compare_frequencies"]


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
    count = None if model.n_dof <= DENSE_EIGEN_LIMIT else min(model.n_dof - 1, 2 * data.n_modes + 4)
    modes = normal_modes(model, theta, n_modes=count)
    pairing = pair_modes(data, modes, threshold=threshold)
    return FrequencyComparison(
        pairing=pairing,
        measured_hz=readonly(data.frequencies_hz[pairing.measured]),
        model_hz=readonly(modes.frequencies_hz[pairing.analytical]),
    )
