"""Where the Cramer-Rao bound stops describing the refinement: RMSE / CRLB against the bound's relative size.

The weak-group warning (``WEAK_GROUP_SD_RTOL`` = 30 % of ``max(|theta|, |theta0|)``)
rests on this measurement. A 270-DOF space truss (``cu.problems.space_truss(10, 2,
6)``, p = 6, theta = theta0 (1 + 0.1 sin(1.7 j))) is measured at 20 DOFs where the 6
lowest modes move. For shape noise of 1, 3, 10 and 20 % of each mode's peak (and
frequency noise of a twentieth of that), ``--trials`` noisy copies are refined by
``cu.update(..., noise=..., refine="ml", bounds=cu.bounds.physical())``. For each
group the script prints, in one run, the bound's relative standard deviation at
the exact values beside the ratio RMSE / CRLB and the mean error in bounds (an
efficient estimator has a ratio near 1 and a bias near 0).

Run:  python benchmarks/bench_weak_groups.py [--trials 40]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import cvxupdate as cu

LEVELS = (0.01, 0.03, 0.1, 0.2)  # shape noise; the frequency noise is a twentieth of it


def truss_case() -> tuple[cu.ParameterizedModel, np.ndarray, cu.ModalData]:
    """The truss, its exact values and its exact modes at the 20 test DOFs."""
    model = cu.problems.space_truss(10, 2, 6)
    exact = model.nominal * (1.0 + 0.1 * np.sin(1.7 * np.arange(1, 7)))
    modes = cu.normal_modes(model.with_nominal(exact), n_modes=6)
    energy = np.sum(modes.shapes**2, axis=1)
    moving = np.flatnonzero(energy > 1e-3 * energy.max())
    dofs = np.sort(np.random.default_rng(0).choice(moving, size=20, replace=False))
    return model, exact, modes.at_dofs(dofs)


def noisy(data: cu.ModalData, rng: np.random.Generator, shapes: float, frequency: float) -> cu.ModalData:
    """``data`` with ``shapes`` x each mode's peak on every entry and ``frequency`` relative on each frequency."""
    peaks = np.abs(data.shapes).max(axis=0)
    measured = data.shapes + shapes * peaks * rng.standard_normal(data.shapes.shape)
    omega = data.omega * (1.0 + frequency * rng.standard_normal(data.n_modes))
    return cu.ModalData.from_omega(measured, omega, data.dofs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=40)
    args = parser.parse_args()
    model, exact, data = truss_case()
    print("| shape noise | group | CRLB rel. sd | RMSE / CRLB | mean error / CRLB | trials |")
    print("|---:|---|---:|---:|---:|---:|")
    for level in LEVELS:
        noise = cu.NoiseModel(frequency=level / 20, shapes=level)
        bound = cu.crlb(model, data, noise, theta=exact)
        errors = []
        start = time.perf_counter()
        for trial in range(args.trials):
            measured = noisy(data, np.random.default_rng(100 + trial), level, level / 20)
            try:
                result = cu.update(model, measured, noise=noise, refine="ml", bounds=cu.bounds.physical())
            except cu.CvxUpdateError:  # a trial the refinement refuses is left out (the column counts them)
                continue
            errors.append(result.theta - exact)
        e = np.array(errors)
        rmse = np.sqrt(np.mean(e**2, axis=0)) / bound.bound
        bias = np.mean(e, axis=0) / bound.bound
        for j, name in enumerate(model.names):
            print(
                f"| {level:.0%} | {name} | {bound.relative[j]:.3f} | {rmse[j]:.2f} | {bias[j]:+.2f} | {len(errors)} |"
            )
        print(f"<!-- {level:.0%}: {time.perf_counter() - start:.0f} s -->", flush=True)


if __name__ == "__main__":
    main()
