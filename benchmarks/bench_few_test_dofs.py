"""The exact path with few test DOFs: where the model with the test DOFs fixed resonates in or near the band.

The exact path (``cu.update(model, data, reduction="dynamic")``) eliminates the
unmeasured DOFs of each mode exactly. Its condensation of mode ``i`` has a pole
wherever an eigenvalue of ``(K_dd(theta), M_dd)``, the model with the test DOFs
fixed, equals ``lambda_i``, and its expansions converge by about ``lambda_max /
mu_1`` per growth of the subspace. Fewer test DOFs move ``mu_1`` down into the
band. This benchmark measures, on ``bench_large.py``'s 96,000-DOF truss (m = 10
exact modes, theta = theta0 (1 + 0.1 sin(1.7 j)), test DOFs drawn where the
modes move), for each number r of test DOFs and p of groups, in one run:

- ``mu_1 / lambda_max``: ``details["fixed_interface"]``, the lowest Ritz value
  of ``(K_dd(theta), M_dd)`` in the exact path's subspace over the highest
  measured eigenvalue (an upper bound of the true ratio); where ``p >= r`` (or at most 10,000 unmeasured DOFs) the
  default takes the direct elimination (no subspace: the ratio is then its
  shift-invert eigenvalue, exact, and the subspace column says ``direct``);
- the floor (``bench_large.make_floor``: one factorization of ``K_dd`` and its
  right-hand sides; median of 3), the exact path's time (one run) and its ratio
  to the floor;
- the largest relative theta error, whether the result says it converged, and
  whether a warning names the fixed-interface eigenvalues as the cause.

Run:  NUMPY_MADVISE_HUGEPAGE=0 python benchmarks/bench_few_test_dofs.py [--dofs 30 60 300] [--groups 6 20]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from bench_large import make_data, make_floor, make_model
from common import median_time

import cvxupdate as cu


def run(r: int, p: int, n: float) -> dict:
    model = make_model("truss", n, p)
    data, exact = make_data(model, r, 10)
    floor, _ = make_floor(model, data)
    floor_time = median_time(floor, 3, warmup=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        start = time.perf_counter()
        result = cu.update(model, data, reduction="dynamic")
        elapsed = time.perf_counter() - start
    return {
        "r": data.dofs.size,
        "p": p,
        "n": model.n_dof,
        "ratio": result.details["fixed_interface"],
        "floor": floor_time,
        "exact": elapsed,
        "error": float(np.max(np.abs(result.theta / exact - 1))),
        "converged": result.converged,
        "explained": any("test DOFs fixed" in w for w in result.warnings),
        # the default's elimination: "direct" where p >= r or the model is small (no subspace; its ratio exact)
        "subspace": result.details["subspace"][-1] if "subspace" in result.details else result.details["elimination"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dofs", type=int, nargs="+", default=[30, 60, 300])
    parser.add_argument("--groups", type=int, nargs="+", default=[6, 20])
    parser.add_argument("--truss", type=float, default=1e5, help="model size (DOFs, about)")
    args = parser.parse_args()
    print(
        "| DOFs | r | p | mu_1 / lambda_max | floor s | exact path s | / floor | theta err | converged | "
        "cause warned | subspace |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for p in args.groups:
        for r in args.dofs:
            row = run(r, p, args.truss)
            print(
                f"| {row['n']:,} | {row['r']} | {row['p']} | {row['ratio']:.3g} | {row['floor']:.2f} | "
                f"{row['exact']:.1f} | {row['exact'] / row['floor']:.1f} | {row['error']:.1e} | "
                f"{'yes' if row['converged'] else 'no'} | {'yes' if row['explained'] else 'no'} | {row['subspace']} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
