"""Issue 16 targets: the ML refinement against the Cramer-Rao bound, Monte Carlo on a process pool, a large truss.

1. Problem 1 (Kabe's 8 DOF), m = 3 and 8, shape noise 1 % and 3 % of each mode's
   peak, frequency noise 0.5 %: RMSE / CRLB and the 99th percentile of
   |error| / CRLB of ``cu.update(..., refine="ml", noise=..., bounds=physical)``
   per spring, its reported standard error over the empirical spread, and its
   time per trial over that of the submatrix solve ``cu.update(model, data)``.
2. ``cu.monte_carlo`` serial and on a ``ProcessPoolExecutor`` (``--workers``,
   default 2): wall time and speed-up, identical samples checked.
3. With ``--large``: the space truss of ``bench_large.py`` (``make_model("truss",
   1e5, 6)``, 96,000 DOF, p = 6, 300 test DOFs, m modes) with 1 % shape noise:
   a few refinements, their error against the bound, and their time over the
   floor of ``bench_large.py`` (one factorization of ``K_dd`` plus its solves).

Run:  python benchmarks/bench_noise.py [--trials 300] [--mc 4000] [--large --large-trials 3 --m 10]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import cvxupdate as cu
from cvxupdate.factorization import factorize

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_large import make_data, make_model


def perturb(data, level, frequency, rng):
    peaks = np.abs(data.shapes).max(axis=0)
    shapes = data.shapes + level * peaks * rng.standard_normal(data.shapes.shape)
    omega = data.omega * (1.0 + frequency * rng.standard_normal(data.n_modes))
    return cu.ModalData.from_omega(shapes, omega, data.dofs)


def problem_1(trials: int, seed: int) -> None:
    kabe = cu.problems.kabe_8dof()
    print("| m | shape noise | spring | RMSE/CRLB | p99 abs err/CRLB | reported/empirical sd |")
    print("|---|---|---|---|---|---|")
    timing = []
    for m in (3, 8):
        for level in (0.01, 0.03):
            noise = cu.NoiseModel(frequency=0.005, shapes=level)
            exact = kabe.exact_modes(m)
            bound = cu.crlb(kabe.model, exact, noise, theta=kabe.exact_theta).bound
            rng = np.random.default_rng(seed)
            estimates, errors, fast_s, ml_s, fallbacks = [], [], 0.0, 0.0, 0
            for _ in range(trials):
                data = perturb(exact, level, 0.005, rng)
                start = time.perf_counter()
                cu.update(kabe.model, data)
                fast_s += time.perf_counter() - start
                start = time.perf_counter()
                result = cu.update(kabe.model, data, refine="ml", noise=noise, bounds=cu.bounds.physical())
                ml_s += time.perf_counter() - start
                estimates.append(result.theta)
                errors.append(result.standard_errors)
                fallbacks += bool(result.details["fallback"])
            theta = np.array(estimates)
            error = np.abs(theta - kabe.exact_theta)
            rmse = np.sqrt(np.mean(error**2, axis=0)) / bound
            p99 = np.percentile(error, 99, axis=0) / bound
            reported = np.mean(errors, axis=0) / theta.std(axis=0, ddof=1)
            for j, name in enumerate(kabe.model.names):
                print(f"| {m} | {level:.0%} | {name} | {rmse[j]:.2f} | {p99[j]:.2f} | {reported[j]:.2f} |")
            timing.append((m, level, 1e3 * fast_s / trials, 1e3 * ml_s / trials, fallbacks))
    print("\n| m | shape noise | submatrix ms/trial | ML ms/trial | ML / submatrix | fallbacks |")
    print("|---|---|---|---|---|---|")
    for m, level, fast, ml, fallbacks in timing:
        print(f"| {m} | {level:.0%} | {fast:.2f} | {ml:.2f} | {ml / fast:.1f} | {fallbacks} |")
    print(f"\n{trials} trials per row, seed {seed}, frequency noise 0.5 %")


def pool(n: int, workers: int) -> None:
    kabe = cu.problems.kabe_8dof()
    data = kabe.exact_modes(3)
    options = {"noise": (0.03, 0.005), "n": n, "seed": 0, "method": "cvxpy", "bounds": cu.bounds.physical()}
    start = time.perf_counter()
    serial = cu.monte_carlo(kabe.model, data, **options)
    serial_s = time.perf_counter() - start
    start = time.perf_counter()
    with ProcessPoolExecutor(workers) as executor:
        pooled = cu.monte_carlo(kabe.model, data, executor=executor, **options)
    pooled_s = time.perf_counter() - start
    same = np.array_equal(serial.samples, pooled.samples)
    print(
        f"\nmonte_carlo, {n} bounded (cvxpy) trials, Problem 1, m = 3: serial {serial_s:.1f} s, "
        f"ProcessPoolExecutor({workers}) {pooled_s:.1f} s (pool start-up included): speed-up "
        f"{serial_s / pooled_s:.2f}; identical samples: {same}; load average {os.getloadavg()[0]:.1f}"
    )


def large(trials: int, m: int, seed: int) -> None:
    model = make_model("truss", 1e5, 6)
    exact_data, exact = make_data(model, 300, m)
    dofs = exact_data.dofs
    noise = cu.NoiseModel(frequency=0.005, shapes=0.01)
    start = time.perf_counter()
    bound = cu.crlb(model, exact_data, noise, theta=exact).bound
    crlb_s = time.perf_counter() - start
    stiffness = model.stiffness()
    dependent = np.setdiff1d(np.arange(model.n_dof), dofs)
    start = time.perf_counter()
    factor = factorize(stiffness[dependent][:, dependent])
    for _ in factor.solve_blocks(stiffness[dependent][:, dofs] @ exact_data.shapes):
        pass
    floor_s = time.perf_counter() - start
    print(
        f"\ntruss: {model.n_dof} DOF, p = {model.n_groups}, r = {dofs.size}, m = {m}; floor {floor_s:.2f} s; "
        f"crlb {crlb_s:.1f} s; CRLB sd / exact: {np.array2string(bound / exact, precision=4)}"
    )
    rng = np.random.default_rng(seed)
    errors = []
    for trial in range(trials):
        data = perturb(exact_data, 0.01, 0.005, rng)
        start = time.perf_counter()
        fast = cu.update(model, data)
        fast_s = time.perf_counter() - start
        start = time.perf_counter()
        result = cu.update(model, data, refine="ml", noise=noise, bounds=cu.bounds.physical())
        ml_s = time.perf_counter() - start
        errors.append(result.theta - exact)
        fast_ratio = np.array2string(np.abs(fast.theta - exact) / bound, precision=2)
        ml_ratio = np.array2string(np.abs(result.theta - exact) / bound, precision=2)
        print(
            f"trial {trial}: submatrix {fast_s:.1f} s, |err|/CRLB {fast_ratio}; ML {ml_s:.1f} s "
            f"({ml_s / floor_s:.1f} x floor, {result.details['n_eigensolutions']} eigensolutions, "
            f"{len(result.history)} steps), |err|/CRLB {ml_ratio}",
            flush=True,
        )
    rmse = np.sqrt(np.mean(np.array(errors) ** 2, axis=0)) / bound
    print(f"ML RMSE / CRLB over {trials} trials: {np.array2string(rmse, precision=2)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--mc", type=int, default=4000, help="Monte Carlo trials for the pool speed-up (0: skip)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--large", action="store_true")
    parser.add_argument("--large-trials", type=int, default=3)
    parser.add_argument("--m", type=int, default=10)
    parser.add_argument("--skip-problem-1", action="store_true")
    args = parser.parse_args()
    if not args.skip_problem_1:
        problem_1(args.trials, args.seed)
    if args.mc:
        pool(args.mc, args.workers)
    if args.large:
        large(args.large_trials, args.m, args.seed)


if __name__ == "__main__":
    main()
