"""Many groups (p = 1000, or any list): the exact path's two eliminations of the unmeasured DOFs, in one run.

The exact path (``cu.update(model, data, reduction="dynamic")``) minimizes each
mode's dynamic condensation residual by Gauss-Newton. It eliminates the unmeasured
DOFs either in one Galerkin subspace grown with one factorization of ``K_dd``
(``elimination="subspace"``) or by one factorization of ``K_dd -
lambda_i M_dd`` per mode and evaluation with the exact Jacobian by ``min(p, r)``
solves per mode (``elimination="direct"``). This benchmark compares the two on
``bench_large.py``'s truss (default 9,600 DOFs; ``--model plate`` its plate), r = 300 test DOFs, m = 10 exact
modes, theta = theta0 (1 + 0.1 sin(1.7 j)), p = 1000 groups (rank 1000 on Guyan's
``L``; ``--groups`` one case per number given, ``--test-dofs`` another r), and
marks the one ``elimination="auto"`` (the default) takes. Printed, for each case in
one run: the floor (``bench_large.make_floor``: one
factorization of ``K_dd`` and its right-hand sides; the mean of its medians of 3
before and after the runs, both printed), then for each
elimination its time, its ratio to the floor, the largest relative theta error,
the steps, whether the result says it converged, and the peak resident memory
above the model and data (``bench_large.PeakMemory``); then the error after each
step of each run. The BLAS that CHOLMOD runs on is printed first: Debian's
reference BLAS (``libsuitesparse-dev`` without ``libopenblas0-pthread``) made
the floor 1.5-2.6 times slower on this benchmark's cases, and the ratios smaller.

Run:  NUMPY_MADVISE_HUGEPAGE=0 python benchmarks/bench_many_groups.py [--model truss] [--dofs 1e4] [--groups 1000 ...]
      [--test-dofs 300] [--only direct]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from bench_large import PeakMemory, cholmod_blas, make_data, make_floor, make_model
from common import median_time

import cvxupdate as cu
from cvxupdate.updating._dynamic_condensation import choose_elimination

ELIMINATIONS = ("subspace", "direct")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", choices=("truss", "plate"), default="truss")
    parser.add_argument("--dofs", type=float, default=1e4)
    parser.add_argument("--groups", type=int, nargs="+", default=[1000], help="one case per number of groups")
    parser.add_argument("--test-dofs", type=int, default=300)
    parser.add_argument("--only", choices=ELIMINATIONS, help="run one elimination only")
    args = parser.parse_args()
    print(f"CHOLMOD's BLAS: {cholmod_blas()}")
    for groups in args.groups:
        run_case(args.model, args.dofs, groups, args.test_dofs, (args.only,) if args.only else ELIMINATIONS)


def run_case(kind: str, dofs: float, groups: int, test_dofs: int, eliminations: tuple[str, ...]) -> None:
    """One model: its floor before and after, and each elimination's row and trace."""
    model = make_model(kind, dofs, groups)
    data, exact = make_data(model, test_dofs, 10)
    floor, _ = make_floor(model, data)
    auto = choose_elimination("auto", model.n_groups, data.n_rows, model.n_dof - data.n_rows)
    print(f"\n{kind}, {model.n_dof} DOFs, p = {model.n_groups}, r = {data.n_rows}, m = {data.n_modes} (auto: {auto})")
    rows, traces = [], {}
    floors = [median_time(floor, 3, warmup=False)]
    for elimination in eliminations:
        with warnings.catch_warnings(), PeakMemory() as memory:
            warnings.simplefilter("ignore")
            start = time.perf_counter()
            result = cu.update(model, data, reduction="dynamic", elimination=elimination)
            elapsed = time.perf_counter() - start
        error = np.abs(result.theta / exact - 1).max()
        traces[elimination] = [np.abs(record.theta / exact - 1).max() for record in result.history]
        rows.append((elimination, elapsed, error, len(result.history), result.converged, memory.mib / 1024))
        print(f"{elimination}: {elapsed:.1f} s", flush=True)
    # The floor again after the runs: this box's speed drifts by up to 1.5 times within one run.
    floors.append(median_time(floor, 3, warmup=False))
    floor_time = float(np.mean(floors))
    print(f"floor {floor_time:.3f} s (before and after the runs: {floors[0]:.3f}, {floors[1]:.3f})\n")
    print("| p | elimination | s | / floor | theta err | steps | converged | peak GiB |")
    print("|---|---|---|---|---|---|---|---|")
    for elimination, elapsed, error, steps, converged, peak in rows:
        print(
            f"| {model.n_groups} | {elimination}{' (auto)' if elimination == auto else ''} | {elapsed:.1f} "
            f"| {elapsed / floor_time:.0f} | {error:.2g} | {steps} | {converged} | {peak:.2f} |"
        )
    for elimination, trace in traces.items():
        print(f"\n{elimination}: error after each step", ", ".join(f"{e:.2g}" for e in trace))


if __name__ == "__main__":
    main()
