"""The convex variants: compile against re-solve, Monte Carlo reuse, and the QP form at many groups.

Three parts, each compared in one run:

1. Kabe's problem (p = 6, one simulated mode): for each option of
   method="cvxpy", the first solve (cvxpy compiles the parameterized problem;
   cvxpy's own compilation time is reported) against the median re-solve with
   new data, which only sets Parameters.
2. cu.monte_carlo, 1000 trials of Kabe's problem (1 mode, 3 % noise,
   theta >= 0): against a plain loop over cu.update (that rebuilds the
   reduction, the system and the result in every trial), per trial.
3. Many groups (q = 1000 random equations with unit columns, bounds z >= -1,
   Tikhonov lam as a Parameter): the two formulations cvxupdate uses, the p x p
   triangular factor as a Parameter (up to solvers.PARAMETER_FACTOR_LIMIT
   groups) and the QP form quad_form(z, psd_wrap(A^T A)) - 2 (A^T b)^T z with
   the linear term as a Parameter (above), against cvxpy's sum_squares(A z - b)
   with A constant; first solve (compile + solve) and re-solve with a new lam.

Run:  python benchmarks/bench_convex.py [--repeat 50] [--large 100 1000]
"""

from __future__ import annotations

import argparse
import platform
import time
import warnings

import numpy as np
from common import median_time

import cvxupdate as cu
from cvxupdate.solvers import _convex as solvers
from cvxupdate.solvers._convex import _least_squares_program, _Program, _Shape

KABE_OPTIONS = {
    "no options": {},
    "theta >= 0": {"bounds": cu.bounds.physical()},
    "relative(0.5)": {"bounds": cu.bounds.relative(0.5)},
    "Tikhonov, lam = 0.01": {"regularization": "tikhonov", "lam": 0.01},
    "Tikhonov, lam by GCV": {"regularization": "tikhonov", "lam": "gcv"},
    "L1 + sign, lam = 1": {"regularization": "l1", "lam": 1.0, "sign": "nonnegative"},
    "L1, lam by GCV (25 solves)": {"regularization": "l1", "lam": "gcv"},
    "psd (LMI 8 x 8)": {"psd": True},
    "all: bounds, weights, Tikhonov GCV, psd": {
        "bounds": cu.bounds.physical(),
        "weights": cu.weights.per_mode([1.0]),
        "regularization": "tikhonov",
        "lam": "gcv",
        "psd": True,
    },
}


def kabe_part(repeat: int) -> None:
    kabe = cu.problems.kabe_8dof()
    data = kabe.simulated.select([0])
    system = cu.build_system(kabe.model, data)
    other = cu.build_system(kabe.model, kabe.orthogonalized.select([0]))
    cu.solve(other, "cvxpy", bounds=(None, 1e9))  # warm up: import cvxpy and Clarabel outside the timings
    seen = _record_programs()
    print("1. Kabe's problem, method='cvxpy' (p = 6): first solve (compiles) vs re-solve with new data\n")
    print("| option | first solve | cvxpy compile | re-solve | first / re-solve |\n|---|---:|---:|---:|---:|")
    for label, options in KABE_OPTIONS.items():
        _least_squares_program.cache_clear()
        seen.clear()
        start = time.perf_counter()
        cu.solve(system, "cvxpy", **options)
        first = time.perf_counter() - start
        compile_time = seen[0]  # of the first solve: a lam curve re-solves the same program
        resolve = median_time(_alternate([system, other], options), repeat)
        print(
            f"| {label} | {1e3 * first:.1f} ms | {1e3 * compile_time:.1f} ms | {1e3 * resolve:.2f} ms "
            f"| {first / resolve:.1f} |"
        )


def _alternate(systems: list, options: dict):
    """A call that solves the systems in turn: every re-solve gets new data."""
    counter = iter(range(10**9))
    return lambda: cu.solve(systems[next(counter) % len(systems)], "cvxpy", **options)


def _record_programs() -> list:
    """Instrument cvxupdate's solve loop to record cvxpy's compilation time of each solve (benchmark only)."""
    seen: list = []
    original = solvers._run

    def spy(program, *args):
        value = original(program, *args)
        seen.append(program.problem.compilation_time or 0.0)
        return value

    solvers._run = spy
    return seen


def monte_carlo_part(trials: int) -> None:
    kabe = cu.problems.kabe_8dof()
    data = kabe.exact_modes(1)
    options = {"method": "cvxpy", "bounds": cu.bounds.physical()}
    start = time.perf_counter()
    cu.monte_carlo(kabe.model, data, noise=0.03, n=trials, seed=0, **options)
    fast = (time.perf_counter() - start) / trials
    rng = np.random.default_rng(0)
    naive_trials = max(trials // 5, 1)
    start = time.perf_counter()
    peaks = np.abs(data.shapes).max(axis=0)
    for _ in range(naive_trials):
        shapes = data.shapes + 0.03 * peaks * rng.standard_normal(data.shapes.shape)
        cu.update(kabe.model, cu.ModalData(shapes, data.eigenvalues), **options)
    naive = (time.perf_counter() - start) / naive_trials
    print("\n2. Monte Carlo, Kabe, 1 mode, 3 % noise, theta >= 0 (cvxpy)\n")
    print("| loop | per trial | total for 1000 | / monte_carlo |\n|---|---:|---:|---:|")
    print(f"| cu.monte_carlo ({trials} trials) | {1e3 * fast:.2f} ms | {1000 * fast:.1f} s | 1.0 |")
    loop = f"| cu.update in a loop ({naive_trials} trials) | {1e3 * naive:.2f} ms | {1000 * naive:.1f} s"
    print(f"{loop} | {naive / fast:.1f} |")


def large_part(sizes: list[int], q: int = 1000) -> None:
    import cvxpy as cp

    print(f"\n3. Many groups: q = {q} equations, bounds z >= -1, Tikhonov lam as a Parameter (Clarabel)\n")
    print(
        "| p | formulation | first solve | re-solve (new lam) | first / sum_squares first |\n|---:|---|---:|---:|---:|"
    )
    rng = np.random.default_rng(0)
    for p in sizes:
        matrix = rng.standard_normal((q, p))
        matrix /= np.linalg.norm(matrix, axis=0)
        rhs = rng.standard_normal(q)
        shape = _Shape(p, p, (True,) * p, (False,) * p, "tikhonov", 0)
        rows = []
        if p <= 200:  # the factor as a Parameter compiles in minutes at p = 1000
            start = time.perf_counter()
            program = _Program(shape)
            q_factor, r_factor = np.linalg.qr(matrix)
            program.factor.value, program.target.value = r_factor, q_factor.T @ rhs
            program.lower.value = -np.ones(p)
            rows.append(("p x p factor as Parameter", *_first_and_resolve(program.problem, program.lam, start)))
        start = time.perf_counter()
        gram = matrix.T @ matrix
        program = _Program(shape, (gram + gram.T) / 2)
        program.linear.value = matrix.T @ rhs
        program.lower.value = -np.ones(p)
        rows.append(("QP form, A^T A constant", *_first_and_resolve(program.problem, program.lam, start)))
        # the direct form
        start = time.perf_counter()
        z = cp.Variable(p)
        lam = cp.Parameter(nonneg=True)
        direct = cp.Problem(cp.Minimize(cp.sum_squares(matrix @ z - rhs) + lam * cp.sum_squares(z)), [z >= -1])
        rows.append(("sum_squares(A z - b), A constant", *_first_and_resolve(direct, lam, start)))
        reference = rows[-1][1]
        for label, first, resolve in rows:
            print(f"| {p} | {label} | {first:.3f} s | {resolve:.3f} s | {first / reference:.2f} |")


def _first_and_resolve(problem, lam, start: float) -> tuple[float, float]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        lam.value = 1e-3
        problem.solve(solver="CLARABEL")
        first = time.perf_counter() - start
        lam.value = 1e-2
        start = time.perf_counter()
        problem.solve(solver="CLARABEL")
    return first, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=50)
    parser.add_argument("--trials", type=int, default=1000)
    parser.add_argument("--large", type=int, nargs="*", default=[100, 1000])
    args = parser.parse_args()
    print(f"{platform.machine()}, Python {platform.python_version()}, medians of {args.repeat} re-solves\n")
    kabe_part(args.repeat)
    monte_carlo_part(args.trials)
    if args.large:
        large_part(args.large)


if __name__ == "__main__":
    main()
