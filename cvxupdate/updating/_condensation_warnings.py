"""The warnings both eliminations of the exact path give: where Gauss-Newton stopped, and a residual left."""

from __future__ import annotations

from .._defaults import CONDENSATION_RESIDUAL_WARN
from ..result import MAX_ITER, STALLED, IterationRecord

__all__ = ["residual_warnings", "stop_warnings"]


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
