"""Figures of an update (matplotlib, ``pip install cvxupdate[plot]``).

Every function returns a :class:`matplotlib.figure.Figure` made without pyplot,
so nothing is shown and no global backend is changed; :func:`save` writes it
(PNG through Agg, atomically) and :func:`render` returns its bytes. matplotlib is imported only when a figure is made.

- :func:`plot_frequencies`: measured, initial and updated natural frequencies.
- :func:`plot_mac`: MAC matrices before and after updating.
- :func:`plot_parameters`: change of every group with its bounds.
- :func:`plot_trials`: parameter error against noise level (Monte Carlo examples).
- :func:`plot_regularization`: the L-curve of a regularized fit.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..io._atomic import write_atomic

__all__ = ["plot_frequencies", "plot_mac", "plot_parameters", "plot_regularization", "plot_trials", "render", "save"]


def _figure(width: float, height: float):
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise ModuleNotFoundError("cvxupdate's plots need matplotlib; pip install 'cvxupdate[plot]'") from None
    return Figure(figsize=(width, height), layout="constrained")


def save(figure: Any, path: str | Path, *, dpi: int = 100) -> Path:
    """Write ``figure`` to ``path`` (the format from the suffix; PNG through Agg), atomically.

    The image is made in memory and written to a temporary file that then replaces
    ``path`` (:func:`cvxupdate.io.write_atomic`): an interrupted save leaves the previous file.
    """
    path = Path(path)
    return write_atomic(path, render(figure, path.suffix.lstrip(".").lower() or "png", dpi=dpi))


def render(figure: Any, format: str = "png", *, dpi: int = 100) -> bytes:
    """The bytes of ``figure`` as an image file of ``format`` (what :func:`save` writes)."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format=format, dpi=dpi)
    return buffer.getvalue()


def plot_frequencies(measured: Any, initial: Any, updated: Any, *, title: str = "Natural frequencies"):
    """Frequency error of the initial and updated models against the measured frequencies, per mode.

    Parameters
    ----------
    measured, initial, updated : (m,) array_like
        Natural frequencies in Hz, mode by mode.
    """
    measured, initial, updated = (np.asarray(v, dtype=float) for v in (measured, initial, updated))
    figure = _figure(6.4, 3.6)
    ax = figure.subplots()
    modes = np.arange(1, measured.size + 1)
    width = 0.38
    for offset, values, label, color in ((-1, initial, "initial", "#b0b0b0"), (1, updated, "updated", "#1f77b4")):
        error = 100.0 * (values - measured) / measured
        ax.bar(modes + offset * width / 2, error, width, label=label, color=color)
    ax.axhline(0.0, color="black", linewidth=0.8)
    ax.set_xticks(modes, [f"{k}\n{f:.3g} Hz" for k, f in zip(modes, measured, strict=True)])
    ax.set_xlabel("mode (measured frequency)")
    ax.set_ylabel("frequency error (%)")
    ax.set_title(title)
    ax.legend()
    return figure


def plot_mac(before: Any, after: Any | None = None, *, title: str = "MAC: measured (rows) vs model (columns)"):
    """Heat maps of the MAC matrix before and (when given) after updating, with the values written in."""
    matrices = [("initial", np.asarray(before, dtype=float))]
    if after is not None:
        matrices.append(("updated", np.asarray(after, dtype=float)))
    figure = _figure(3.4 * len(matrices) + 0.8, 3.4)
    axes = np.atleast_1d(figure.subplots(1, len(matrices)))
    image = None
    for ax, (label, matrix) in zip(axes, matrices, strict=True):
        image = ax.imshow(matrix, vmin=0.0, vmax=1.0, cmap="viridis")
        rows, cols = matrix.shape
        for i in range(rows):
            for j in range(cols):
                ax.text(j, i, f"{matrix[i, j]:.2f}", ha="center", va="center", fontsize=8,
                        color="black" if matrix[i, j] > 0.5 else "white")  # fmt: skip
        ax.set_xticks(range(cols), [str(j + 1) for j in range(cols)])
        ax.set_yticks(range(rows), [str(i + 1) for i in range(rows)])
        ax.set_xlabel("model mode")
        ax.set_ylabel("measured mode")
        ax.set_title(label)
    figure.colorbar(image, ax=list(axes), shrink=0.8, label="MAC")
    figure.suptitle(title, fontsize=10)
    return figure


def plot_parameters(
    names: Sequence[str],
    nominal: Any,
    updated: Any,
    *,
    lower: Any = None,
    upper: Any = None,
    active: Any = None,
    title: str = "Group parameters",
):
    """Change of every group value from nominal, in percent, with its bounds.

    Bounds are drawn as short black bars at the change they allow, when they
    lie within twice the largest change (a bound far away does not squash
    the view); groups whose value sits on a bound (``active`` non-zero) are
    drawn in red.
    """
    nominal, updated = np.asarray(nominal, dtype=float), np.asarray(updated, dtype=float)
    p = nominal.size
    safe = np.where(nominal != 0, nominal, 1.0)
    change = 100.0 * (updated - nominal) / safe
    active = np.zeros(p) if active is None else np.asarray(active)
    span = max(2.0 * float(np.max(np.abs(change))), 5.0)
    figure = _figure(max(4.8, 0.6 * p + 2.0), 3.6)
    ax = figure.subplots()
    x = np.arange(p)
    bars = ax.bar(x, change, 0.6, color=np.where(active != 0, "#d62728", "#1f77b4"))
    ax.bar_label(bars, labels=[f"{c:+.1f} %" for c in change], fontsize=8, padding=2)
    for side, values in (("lower bound", lower), ("upper bound", upper)):
        if values is None:
            continue
        bound = 100.0 * (np.broadcast_to(np.asarray(values, dtype=float), (p,)) - nominal) / safe
        shown = np.isfinite(bound) & (np.abs(bound) <= span)
        if shown.any():
            ax.scatter(x[shown], bound[shown], marker="_", s=400, color="black", label=side, zorder=3)
    ax.axhline(0.0, color="black", linewidth=0.8)
    ax.set_ylim(-span * 1.1, span * 1.1)
    ax.set_xticks(x, list(names))
    ax.set_ylabel("change from nominal (%)")
    ax.set_title(title + ("  (red: on a bound)" if np.any(active != 0) else ""))
    if ax.get_legend_handles_labels()[0]:
        ax.legend()
    return figure


def plot_trials(
    noise: Any,
    errors: Mapping[str, Any],
    *,
    xlabel: str = "noise (% of peak)",
    ylabel: str = "median parameter error (%)",
    title: str = "Noisy modes",
):
    """Lines of an error measure against noise level, one per method (Monte Carlo examples).

    Parameters
    ----------
    noise : (k,) array_like
        The noise levels.
    errors : mapping of str to (k,) array_like
        One curve per label.
    """
    noise = np.asarray(noise, dtype=float)
    figure = _figure(5.6, 3.6)
    ax = figure.subplots()
    for label, values in errors.items():
        ax.plot(noise, np.asarray(values, dtype=float), marker="o", label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    return figure


def plot_regularization(
    weights: Any,
    residual_norms: Any,
    solution_norms: Any,
    *,
    chosen: float | None = None,
    title: str = "L-curve",
):
    """The L-curve: ``||L s - r||`` against ``||s||`` (or the regularization term), log-log.

    Parameters
    ----------
    weights : (k,) array_like
        The regularization weights ``lambda``, written beside the points.
    residual_norms, solution_norms : (k,) array_like
    chosen : float, optional
        The weight picked; its point is marked.
    """
    weights = np.asarray(weights, dtype=float)
    residual_norms, solution_norms = np.asarray(residual_norms, dtype=float), np.asarray(solution_norms, dtype=float)
    figure = _figure(5.2, 4.0)
    ax = figure.subplots()
    ax.loglog(residual_norms, solution_norms, marker="o", markersize=3)
    for w, x, y in list(zip(weights, residual_norms, solution_norms, strict=True))[:: max(1, weights.size // 6)]:
        ax.annotate(f"{w:.2g}", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
    if chosen is not None:
        k = int(np.argmin(np.abs(np.log(weights) - np.log(chosen))))
        ax.loglog(residual_norms[k], solution_norms[k], marker="*", markersize=12, color="#d62728", linestyle="none",
                  label=f"lambda = {weights[k]:.3g}")  # fmt: skip
        ax.legend()
    ax.set_xlabel("residual norm ||L s - r||")
    ax.set_ylabel("regularization norm")
    ax.set_title(title)
    return figure
