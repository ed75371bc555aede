"""Shared by the benchmarks: a plane-truss lattice of any size, test DOFs, a median timer, the THP policy."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

import cvxupdate as cu
from cvxupdate.elements import Bar, assemble


def lattice(nx: int, ny: int, regions: int = 4) -> cu.ParameterizedModel:
    """A plane truss of nx x ny nodes, pinned on its left edge.

    Horizontal, vertical and diagonal bars form three bar types, each split into
    ``regions`` bands along x: ``3 * regions`` groups.
    """
    coordinates = np.array([(i, j) for i in range(nx) for j in range(ny)], dtype=float)

    def node(i, j):
        return i * ny + j

    def group(kind, i):
        return f"{kind}{min(regions - 1, i * regions // nx)}"

    bars = []
    for i in range(nx):
        for j in range(ny):
            if i + 1 < nx:
                bars.append(Bar(group("h", i), node(i, j), node(i + 1, j)))
            if j + 1 < ny:
                bars.append(Bar(group("v", i), node(i, j), node(i, j + 1)))
            if i + 1 < nx and j + 1 < ny:
                bars.append(Bar(group("d", i), node(i, j), node(i + 1, j + 1)))
    names = [f"{kind}{r}" for kind in "hvd" for r in range(regions)]
    nominal = {name: 1000.0 for name in names}
    constrained = [2 * node(0, j) + c for j in range(ny) for c in (0, 1)]
    return assemble(bars, np.ones(2 * nx * ny), nominal, coordinates=coordinates, constrained=constrained)


def test_dofs(model: cu.ParameterizedModel, count: int, seed: int = 0) -> np.ndarray:
    """``count`` distinct DOFs spread over the model, reproducibly."""
    rng = np.random.default_rng(seed)
    return np.sort(rng.choice(model.n_dof, size=count, replace=False))


def median_time(function: Callable[[], object], repeat: int, warmup: bool = True) -> float:
    """Median wall time of ``repeat`` calls, after one untimed call when ``warmup``."""
    if warmup:
        function()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def transparent_huge_pages() -> str:
    """The kernel's THP policy, e.g. "enabled=madvise, defrag=madvise"."""
    values = []
    for name in ("enabled", "defrag"):
        try:
            with open(f"/sys/kernel/mm/transparent_hugepage/{name}") as f:
                text = f.read()
        except OSError:
            return "unknown"
        chosen = text[text.find("[") + 1 : text.find("]")] if "[" in text else text.strip()
        values.append(f"{name}={chosen}")
    return ", ".join(values)
