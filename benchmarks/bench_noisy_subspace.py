"""Noisy modes on the exact path: does the subspace elimination end where the exact gradient vanishes?

With noisy shapes the residual of the exact path is not zero at the answer,
and the subspace elimination's Galerkin Jacobian gives the exact gradient only
where its subspace holds the gradient's duals ``D_dd^{-1} D_da e_i`` as well
as the expansions (``details["dual_errors"]``: the checks where Gauss-Newton
settled). This benchmark measures, on small space trusses
(``cu.problems.space_truss``; theta = theta0 (1 + 0.1 sin(1.7 j)), the lowest
modes at evenly spaced DOFs, multiplicative noise on every shape entry, seed 0),
in one run each:

- the subspace elimination and the direct elimination (``elimination="direct"``,
  whose Jacobian is exact), each one run: time, the subspace's over the direct elimination's, and
  whether each says it converged;
- at each result, the largest relative Gauss-Newton step of the exact Jacobian
  (the direct elimination's, evaluated at that theta): zero at a stationary
  point of the exact residual, up to that step's round-off (the direct
  elimination's own value beside it: where the cost no longer resolves a
  step, its line search judges the step by the exact gradient);
- how many duals checks the subspace run made.

Run:  python benchmarks/bench_noisy_subspace.py
"""

from __future__ import annotations

import platform
import time

import numpy as np

import cvxupdate as cu
from cvxupdate.updating._direct_condensation import _DirectCondensation

#: (bays, cells, groups, test DOFs, modes, shape noise)
CASES = (
    (20, 2, 3, 40, 3, 0.003),
    (20, 2, 4, 40, 4, 0.003),
    (30, 2, 3, 40, 4, 0.003),
    (20, 1, 3, 80, 4, 0.01),
    (30, 1, 4, 40, 4, 0.01),
    (20, 2, 4, 80, 3, 0.003),
    (30, 2, 6, 120, 6, 0.01),
)


def noisy_case(bays: int, cells: int, groups: int, n_test: int, n_modes: int, noise: float):
    model = cu.problems.space_truss(bays, cells, groups)
    exact = model.nominal * (1 + 0.1 * np.sin(1.7 * np.arange(1, model.n_groups + 1)))
    dofs = np.arange(0, model.n_dof, max(1, model.n_dof // n_test))[:n_test]
    data = cu.normal_modes(model.with_nominal(exact), n_modes=n_modes).at_dofs(dofs)
    scale = 1 + noise * np.random.default_rng(0).standard_normal(data.shapes.shape)
    return model, cu.ModalData(data.shapes * scale, data.eigenvalues, dofs=data.dofs)


def exact_step(problem: _DirectCondensation, theta: np.ndarray) -> float:
    """The largest relative Gauss-Newton step of the exact Jacobian at ``theta`` (nan at a pole)."""
    evaluated = problem.evaluate(theta)
    if evaluated is None:
        return float("nan")
    errors, jacobian, _ = evaluated
    return float(np.max(np.abs(np.linalg.lstsq(jacobian, -errors, rcond=None)[0] / theta)))


def main() -> None:
    print(f"{platform.machine()}, Python {platform.python_version()}, cvxupdate {cu.__version__}")
    print(
        "\n| DOFs | p | r | m | noise | subspace s | direct s | subspace / direct | converged (subspace, direct) "
        "| exact GN step at the subspace's result | at the direct's | duals checks |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for case in CASES:
        model, noisy = noisy_case(*case)
        times, results = [], []
        for elimination in ("subspace", "direct"):
            start = time.perf_counter()
            results.append(cu.update(model, noisy, reduction="dynamic", elimination=elimination))
            times.append(time.perf_counter() - start)
        problem = _DirectCondensation(model, noisy, "auto")
        subspace, direct = results
        print(
            f"| {model.n_dof:,} | {model.n_groups} | {noisy.dofs.size} | {noisy.n_modes} | {case[-1]:g} "
            f"| {times[0]:.3g} | {times[1]:.3g} | {times[0] / times[1]:.2f} | {subspace.converged}, {direct.converged} "
            f"| {exact_step(problem, subspace.theta):.2g} | {exact_step(problem, direct.theta):.2g} "
            f"| {len(subspace.details.get('dual_errors', ()))} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
