"""Problem 2 beyond the paper: three paths from five measured DOFs to the corrected springs.

The paper's Table 10 fits once through the Guyan TAM built from the analytical
stiffness and keeps the reduction's error ("since the error produced by the
reduction procedure will not be corrected"). Set beside it: the iterated SEREP
TAM and the modal dynamic residual, both of which remove that error, and, for
reference, the other one-shot and iterated reductions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import problems
from ..result import UpdateResult
from ..updating._update import update

__all__ = ["IncompletePath", "format_incomplete", "incomplete_comparison"]

#: The paths ``cvxupdate paper`` shows: label, then the keywords of :func:`cvxupdate.update`.
PATHS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("Guyan, one shot (paper)", {"reduction": "guyan"}),
    ("SEREP, iterated", {"reduction": "serep", "iterate": True}),
    ("dynamic residual", {"method": "dynamic-residual"}),
)

#: The other reductions, for reference (shown as one line each).
OTHERS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("IRS, one shot", {"reduction": "irs"}),
    ("SEREP, one shot", {"reduction": "serep"}),
    ("Guyan, iterated", {"reduction": "guyan", "iterate": True}),
    ("IRS, iterated", {"reduction": "irs", "iterate": True}),
)


@dataclass(frozen=True)
class IncompletePath:
    """One way of fitting Problem 2's incomplete modes, with its result."""

    label: str
    result: UpdateResult
    exact: np.ndarray

    @property
    def error(self) -> float:
        """The largest relative error of a spring constant."""
        return float(np.max(np.abs(self.result.theta / self.exact - 1.0)))

    @property
    def steps(self) -> int:
        """How many fits (iterated TAM) or Gauss-Newton steps (dynamic residual); 1 for one shot."""
        return max(len(self.result.history), 1)


def incomplete_comparison(modes: Sequence[int] = (0, 1), method: str = "normal") -> tuple[IncompletePath, ...]:
    """Fit Problem 2 (exact modes at DOFs 2, 5, 6, 7, 8) by every path in :data:`PATHS` and :data:`OTHERS`.

    Parameters
    ----------
    modes : sequence of int, default (0, 1)
        The exact modes used (0-based): modes 1 and 2, as in Table 10's first column.
    method : {"normal", "lstsq", "cvxpy"}, default "normal"
        The solve method of the paths through a TAM.
    """
    tam = problems.kabe_tam()
    data = tam.exact_modes(max(modes) + 1).select(list(modes))
    return tuple(
        IncompletePath(label, update(tam.model, data, **{"method": method, **options}), tam.exact_theta)
        for label, options in PATHS + OTHERS
    )


def format_incomplete(paths: Sequence[IncompletePath]) -> str:
    """The three paths side by side (spring constants, largest error, steps), then the other reductions."""
    main = paths[: len(PATHS)]
    # Every path is a cvxupdate.update fit: it has an updated model and group values.
    assert main[0].result.model is not None, "an update has an updated model"
    names = main[0].result.model.names
    thetas = [_theta(path.result) for path in main]
    lines = [
        "Incomplete test DOFs: Problem 2, exact modes 1 and 2 at DOFs 2, 5, 6, 7, 8",
        f"  {'group':8}{'exact':>8}" + "".join(f"{path.label:>26}" for path in main),
    ]
    for j, name in enumerate(names):
        lines.append(f"  {name:8}{main[0].exact[j]:>8.4g}" + "".join(f"{theta[j]:>26.10f}" for theta in thetas))
    lines.append(f"  {'max err':16}" + "".join(f"{path.error:>26.3g}" for path in main))
    lines.append(f"  {'fits/steps':16}" + "".join(f"{path.steps:>26d}" for path in main))
    lines += ["", "  other reductions (largest relative error of a spring, fits):"]
    for path in paths[len(PATHS) :]:
        lines.append(f"  {path.label:24}{path.error:>12.3g}{path.steps:>6d}")
    return "\n".join(lines)


def _theta(result: UpdateResult) -> np.ndarray:
    """The group values of a :func:`cvxupdate.update` fit, which always has them."""
    assert result.theta is not None, f"{result.method} gave no group values"
    return result.theta
