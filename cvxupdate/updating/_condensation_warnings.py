"""The warnings both eliminations of the exact path give: where Gauss-Newton stopped, a residual left, and
the model with the test DOFs fixed resonating in or near the measured band."""

from __future__ import annotations

import numpy as np

from .._defaults import CONDENSATION_NEAR_BAND, CONDENSATION_RESIDUAL_WARN
from ..result import MAX_ITER, STALLED, IterationRecord

__all__ = ["fixed_interface_warnings", "moving_dofs", "relative_residual", "residual_warnings", "stop_warnings"]

#: Why a fixed-interface eigenvalue just above the band slows the subspace path (its expansions).
SLOW_EXPANSIONS = "the expansions converge slowly (by about that ratio's inverse per growth) and swing with theta"


def relative_residual(errors: np.ndarray, scale: float) -> float:
    """``||e|| / scale``, the residual over the size of its terms (``||K_aa(theta) phi||``); ``||e||`` where
    that size is zero."""
    norm = float(np.linalg.norm(errors))
    return norm / scale if scale > 0 else norm


def moving_dofs(modes: np.ndarray, dofs: np.ndarray) -> np.ndarray:
    """The entries of ``dofs`` (the rows of ``modes``) at which each mode (a column, lowest first) moves
    most, each DOF once in the modes' order: ``details["fixed_interface_dofs"]``."""
    peaks = np.argmax(np.abs(modes), axis=0) if modes.shape[1] else np.zeros(0, dtype=int)
    return dofs[list(dict.fromkeys(peaks.tolist()))]


def stop_warnings(status: str, history: list[IterationRecord], tol: float, limits: str) -> tuple[str, ...]:
    """A warning where the run did not settle within ``limits`` (what ran out) or its line search stalled."""
    if status == MAX_ITER:
        last = f"{history[-1].relative_change:.3g}" if history else "none"
        return (f"Gauss-Newton did not settle (last relative step {last}, tol = {tol:g}) within {limits}",)
    if status == STALLED:
        return ("the line search could not reduce the condensation residual; theta is the last accepted step",)
    return ()


def residual_warnings(relative_residual: float, remedy: str = "") -> tuple[str, ...]:
    """A warning where the condensation residual is above CONDENSATION_RESIDUAL_WARN of its terms' size."""
    if relative_residual <= CONDENSATION_RESIDUAL_WARN:
        return ()
    return (
        f"the condensation residual at this theta is {relative_residual:.2g} of the size of its terms "
        "(||K_aa(theta) phi||; exact modes leave round-off, 1 % shape noise a few 1e-4): the data are not "
        f"reproduced, a local minimum or a model that cannot reproduce them{remedy}",
    )


def fixed_interface_warnings(ratios: np.ndarray, near_dofs: np.ndarray, near: str = SLOW_EXPANSIONS) -> tuple[str, ...]:
    """A warning, for a run that did not converge, where the model with the test DOFs fixed has an eigenvalue
    below ``CONDENSATION_NEAR_BAND`` times the highest measured one (``ratios``, ascending, over it), naming
    the cause (a non-positive one, one in the band, or ``near``: what one just above it does) and the DOFs
    where those modes move most (``near_dofs``)."""
    lowest = float(ratios[0]) if ratios.size else np.inf
    if lowest >= CONDENSATION_NEAR_BAND:
        return ()
    if lowest <= 0:
        return (
            "K_dd(theta) is not positive definite at this theta (the model with the test DOFs fixed has a "
            "non-positive eigenvalue): the estimate is not a physical stiffness; bounds that keep it "
            "physical (bounds=cu.bounds.physical()) hold in every step",
        )
    in_band = int(np.count_nonzero(ratios <= 1.0))
    if in_band:
        why = (
            f"at least {in_band} eigenvalue(s) of the model with the test DOFs fixed lie at or below the "
            f"highest measured one (the lowest at most {lowest:.3g} times it): each mode's condensation "
            "has poles where theta moves them across its eigenvalue, and Gauss-Newton can stop short of "
            "the solution or at another minimum"
        )
    else:
        why = (
            "the lowest eigenvalue of the model with the test DOFs fixed lies at most "
            f"{lowest:.3g} times the highest measured one: {near}"
        )
    shown = near_dofs[:8].tolist()
    return (
        f"{why}; test DOFs where those modes move (details['fixed_interface_dofs']: {shown}"
        f"{' ...' if near_dofs.size > 8 else ''}) raise them",
    )
