"""Noisy modes: unbounded (normal equations) against bounded (cvxpy, theta >= 0) updates.

Kabe's 8-DOF problem (the paper's Problem 1). Each trial takes the exact model's
first m modes (m = 1, 2, 3), adds Gaussian noise to the shapes (standard
deviation = level x the largest entry of each mode) and to the frequencies
(relative standard deviation --frequency-noise), and updates the analytical
model twice: by the paper's normal equations (Eq. 22) and by cvxpy/Clarabel with
the bound theta >= 0. It reports, per noise level and number of modes, the
median parameter error (the mean over the six springs of |theta_j / exact_j - 1|,
so that the small springs k5, k6 count as much as k1), its 90th percentile, and
the fraction of physically realizable results (every spring constant >= 0).
Seeded: the same command prints the same table.

Run:  python examples/noisy_modes.py [--trials 300] [--seed 0] [--plot noisy_modes.png]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import cvxupdate as cu


def perturb(data: cu.ModalData, level: float, frequency_noise: float, rng: np.random.Generator) -> cu.ModalData:
    """Additive shape noise scaled to each mode's peak, relative noise on the frequencies."""
    peaks = np.abs(data.shapes).max(axis=0)
    shapes = data.shapes + level * peaks * rng.standard_normal(data.shapes.shape)
    omega = data.omega * (1.0 + frequency_noise * rng.standard_normal(data.n_modes))
    return cu.ModalData.from_omega(shapes, np.abs(omega), data.dofs)


def study(levels, mode_counts, trials, frequency_noise, seed):
    kabe = cu.problems.kabe_8dof()
    exact = kabe.exact_theta
    modes = kabe.exact_modes(max(mode_counts))
    rng = np.random.default_rng(seed)
    rows = []
    for level in levels:
        for m in mode_counts:
            errors = {"normal": [], "bounded": []}
            realizable = {"normal": 0, "bounded": 0}
            failures = 0
            for _ in range(trials):
                data = perturb(modes.select(list(range(m))), level, frequency_noise, rng)
                try:
                    fits = {
                        "normal": cu.update(kabe.model, data, method="normal"),
                        "bounded": cu.update(kabe.model, data, method="cvxpy", bounds=(0.0, None)),
                    }
                except cu.CvxUpdateError:
                    failures += 1
                    continue
                for key, fit in fits.items():
                    errors[key].append(float(np.mean(np.abs(fit.theta / exact - 1.0))))
                    realizable[key] += bool(np.all(fit.theta >= 0))
            done = trials - failures
            if done == 0:
                raise SystemExit(f"no trial at noise {level:.0%} with {m} mode(s) was identifiable")
            rows.append(
                {
                    "level": level,
                    "modes": m,
                    "trials": done,
                    "failures": failures,
                    **{f"median_{k}": float(np.median(v)) for k, v in errors.items()},
                    **{f"p90_{k}": float(np.percentile(v, 90)) for k, v in errors.items()},
                    **{f"realizable_{k}": realizable[k] / done for k in realizable},
                    "errors": {k: np.array(v) for k, v in errors.items()},
                }
            )
    return rows


def print_table(rows) -> None:
    print(f"{'noise':>6} {'modes':>5} {'trials':>6} | {'median err':>21} | {'90th pct err':>21} | {'realizable':>19}")
    print(
        f"{'':>6} {'':>5} {'':>6} | {'normal':>10} {'bounded':>10} | {'normal':>10} {'bounded':>10} | "
        f"{'normal':>9} {'bounded':>9}"
    )
    for row in rows:
        print(
            f"{row['level']:>6.0%} {row['modes']:>5} {row['trials']:>6} | "
            f"{row['median_normal']:>10.2%} {row['median_bounded']:>10.2%} | "
            f"{row['p90_normal']:>10.2%} {row['p90_bounded']:>10.2%} | "
            f"{row['realizable_normal']:>9.1%} {row['realizable_bounded']:>9.1%}"
            + (f"  ({row['failures']} not identifiable)" if row["failures"] else "")
        )


def plot(rows, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    levels = sorted({row["level"] for row in rows})
    modes = sorted({row["modes"] for row in rows})
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for index, m in enumerate(modes):
        sel = [r for r in rows if r["modes"] == m]
        marker, color = "osd^v"[index % 5], f"C{index}"
        for key, style in (("normal", "-"), ("bounded", "--")):
            axes[0].plot(
                [100 * r["level"] for r in sel],
                [100 * r[f"median_{key}"] for r in sel],
                style,
                marker=marker,
                color=color,
                label=f"{m} mode(s), {key}",
            )
            axes[1].plot(
                [100 * r["level"] for r in sel],
                [100 * r[f"realizable_{key}"] for r in sel],
                style,
                marker=marker,
                color=color,
                label=f"{m} mode(s), {key}",
            )
    axes[0].set(
        xlabel="shape noise, % of mode peak", ylabel="median of mean |theta_j/exact_j - 1|, %", title="Parameter error"
    )
    axes[1].set(
        xlabel="shape noise, % of mode peak",
        ylabel="% of trials with every k >= 0",
        title="Physically realizable results",
        ylim=(0, 105),
    )
    axes[0].set_xticks([100 * x for x in levels])
    axes[1].set_xticks([100 * x for x in levels])
    axes[1].legend(fontsize=7, loc="lower left")
    fig.suptitle("Kabe's 8-DOF problem: normal equations vs cvxpy with theta >= 0")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--levels", type=float, nargs="+", default=[0.01, 0.03, 0.10])
    parser.add_argument("--modes", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument(
        "--frequency-noise",
        type=float,
        default=0.005,
        help="relative standard deviation of the frequency noise (default 0.5%%)",
    )
    parser.add_argument("--plot", default="noisy_modes.png", help="where to save the figure (needs matplotlib)")
    args = parser.parse_args()

    start = time.perf_counter()
    rows = study(args.levels, args.modes, args.trials, args.frequency_noise, args.seed)
    elapsed = time.perf_counter() - start
    print_table(rows)
    print(
        f"\n{args.trials} trials per row, seed {args.seed}, frequency noise {args.frequency_noise:.1%}, {elapsed:.1f} s"
    )
    try:
        plot(rows, args.plot)
    except ImportError:
        print("matplotlib is not installed: no plot (pip install 'cvxupdate[plot]')")
    else:
        print(f"plot saved to {args.plot}")


if __name__ == "__main__":
    main()
