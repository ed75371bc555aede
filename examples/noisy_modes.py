"""Noisy modes: unbounded, bounded, Tikhonov (GCV) and bounded + Tikhonov updates compared.

Kabe's 8-DOF problem (the paper's Problem 1). Each trial takes the exact model's
first m modes (m = 1, 2, 3), adds Gaussian noise to the shapes (standard
deviation = level x the largest entry of each mode) and to the frequencies
(relative standard deviation --frequency-noise), and updates the analytical
model four ways:

- LS: the paper's normal equations (Eq. 22), unbounded;
- Tik: Tikhonov toward the nominal model, lam by GCV (normal equations);
- B+Tik: cvxpy/Clarabel with theta >= 0 and Tikhonov, lam by GCV;
- B: cvxpy/Clarabel with theta >= 0 (cu.bounds.physical()).

It reports, per noise level and number of modes, the median parameter error
(the mean over the six springs of |theta_j / exact_j - 1|, so that the small
springs k5, k6 count as much as k1), its 90th percentile, the median frequency
error of the updated model (mean over the m modes of |f_j / exact f_j - 1|; a
model that is not positive definite has no frequencies and counts as missing),
and the fraction of physically realizable results (every spring constant >= 0).
Seeded: the same command prints the same table.

Run:  python examples/noisy_modes.py [--trials 300] [--seed 0] [--plot noisy_modes.png]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import cvxupdate as cu

#: The four updates, in the table's column order (the bounded fit last).
VARIANTS = {
    "LS": {"method": "normal"},
    "Tik": {"method": "normal", "regularization": "tikhonov", "lam": "gcv"},
    "B+Tik": {"method": "cvxpy", "bounds": cu.bounds.physical(), "regularization": "tikhonov", "lam": "gcv"},
    "B": {"method": "cvxpy", "bounds": cu.bounds.physical()},
}


def perturb(data: cu.ModalData, level: float, frequency_noise: float, rng: np.random.Generator) -> cu.ModalData:
    """Additive shape noise scaled to each mode's peak, relative noise on the frequencies."""
    peaks = np.abs(data.shapes).max(axis=0)
    shapes = data.shapes + level * peaks * rng.standard_normal(data.shapes.shape)
    omega = data.omega * (1.0 + frequency_noise * rng.standard_normal(data.n_modes))
    return cu.ModalData.from_omega(shapes, np.abs(omega), data.dofs)


def frequency_error(result: cu.UpdateResult, exact_hz: np.ndarray) -> float:
    """Mean relative error of the updated model's first frequencies; NaN if it has none (not definite)."""
    if np.any(result.theta < 0):
        eigenvalues = np.linalg.eigvalsh(result.stiffness.toarray())
        if eigenvalues[0] <= 0:
            return float("nan")
    try:
        modes = cu.normal_modes(result.model, n_modes=exact_hz.size)
    except cu.ModelError:
        return float("nan")
    return float(np.mean(np.abs(modes.frequencies_hz / exact_hz - 1.0)))


def study(levels, mode_counts, trials, frequency_noise, seed):
    kabe = cu.problems.kabe_8dof()
    exact = kabe.exact_theta
    modes = kabe.exact_modes(max(mode_counts))
    rng = np.random.default_rng(seed)
    rows = []
    for level in levels:
        for m in mode_counts:
            errors = {key: [] for key in VARIANTS}
            frequencies = {key: [] for key in VARIANTS}
            realizable = dict.fromkeys(VARIANTS, 0)
            failures = 0
            exact_hz = modes.frequencies_hz[:m]
            for _ in range(trials):
                data = perturb(modes.select(list(range(m))), level, frequency_noise, rng)
                try:
                    fits = {key: cu.update(kabe.model, data, **options) for key, options in VARIANTS.items()}
                except cu.CvxUpdateError:
                    failures += 1
                    continue
                for key, fit in fits.items():
                    errors[key].append(float(np.mean(np.abs(fit.theta / exact - 1.0))))
                    frequencies[key].append(frequency_error(fit, exact_hz))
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
                    "median": {k: float(np.median(v)) for k, v in errors.items()},
                    "p90": {k: float(np.percentile(v, 90)) for k, v in errors.items()},
                    "frequency": {k: _median_of_finite(v) for k, v in frequencies.items()},
                    "realizable": {k: realizable[k] / done for k in realizable},
                }
            )
    return rows


def _median_of_finite(values) -> float:
    finite = np.asarray(values)[np.isfinite(values)]
    return float(np.median(finite)) if finite.size else float("nan")


def _cell(value: float, digits: int) -> str:
    return f"{'-':>7}" if not np.isfinite(value) else f"{value:>7.{digits}%}"


def print_table(rows) -> None:
    keys = list(VARIANTS)
    width = 7 * len(keys)
    groups = ("median param err", "90th pct param err", "median freq err", "realizable")
    print(f"{'noise':>5} {'modes':>5} {'trials':>6} | " + " | ".join(f"{g:>{width - 1}}" for g in groups))
    print(f"{'':>5} {'':>5} {'':>6} | " + " | ".join("".join(f"{k:>7}" for k in keys)[1:] for _ in groups))
    for row in rows:
        cells = [
            "".join(f"{row['median'][k]:>7.1%}" for k in keys)[1:],
            "".join(f"{row['p90'][k]:>7.1%}" for k in keys)[1:],
            "".join(_cell(row["frequency"][k], 2) for k in keys)[1:],
            "".join(f"{row['realizable'][k]:>7.1%}" for k in keys)[1:],
        ]
        note = f"  ({row['failures']} not identifiable)" if row["failures"] else ""
        print(f"{row['level']:>5.0%} {row['modes']:>5} {row['trials']:>6} | " + " | ".join(cells) + note)


def plot(rows, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    levels = sorted({row["level"] for row in rows})
    modes = sorted({row["modes"] for row in rows})
    fig, axes = plt.subplots(1, 4, figsize=(20, 4.4))
    styles = {"LS": "-", "Tik": ":", "B+Tik": "-.", "B": "--"}
    for index, m in enumerate(modes):
        sel = [r for r in rows if r["modes"] == m]
        x = [100 * r["level"] for r in sel]
        for key, style in styles.items():
            label = f"{m} mode(s), {key}"
            color, marker = f"C{index}", "osd^v"[index % 5]
            axes[0].plot(x, [100 * r["median"][key] for r in sel], style, marker=marker, color=color, label=label)
            axes[1].plot(x, [100 * r["frequency"][key] for r in sel], style, marker=marker, color=color, label=label)
            axes[2].plot(x, [100 * r["realizable"][key] for r in sel], style, marker=marker, color=color, label=label)
    axes[0].set(xlabel="shape noise, % of mode peak", ylabel="median of mean |theta_j/exact_j - 1|, %")
    axes[0].set_title("Parameter error")
    axes[1].set(xlabel="shape noise, % of mode peak", ylabel="median mean |f/f_exact - 1|, %", yscale="log")
    axes[1].set_title("Frequency error of the updated model")
    axes[2].set(xlabel="shape noise, % of mode peak", ylabel="% of trials with every k >= 0", ylim=(0, 105))
    axes[2].set_title("Physically realizable results")
    for axis in axes:
        axis.set_xticks([100 * x for x in levels])
    axes[2].legend(fontsize=6, loc="lower left", ncol=2)
    lam_curve(axes[3])
    fig.suptitle("Kabe's 8-DOF problem: least squares, Tikhonov (GCV), theta >= 0, and both")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def lam_curve(axis) -> None:
    """The GCV function of one trial (3 % noise, 2 modes, seed 0) with the lam that GCV and the L-curve pick."""
    kabe = cu.problems.kabe_8dof()
    data = perturb(kabe.exact_modes(2), 0.03, 0.005, np.random.default_rng(0))
    gcv = cu.update(kabe.model, data, regularization="tikhonov", lam="gcv")
    corner = cu.update(kabe.model, data, regularization="tikhonov", lam="lcurve")
    curve = gcv.details["lam_curve"]
    axis.loglog(curve["lam"], curve["gcv"], "k-", label="GCV(lam)")
    axis.axvline(gcv.lam, color="C0", linestyle="--", label=f"GCV: lam = {gcv.lam:.2g}")
    axis.axvline(corner.lam, color="C1", linestyle=":", label=f"L-curve corner: lam = {corner.lam:.2g}")
    axis.set(xlabel="lam (column-scaled problem)", ylabel="||A z - b||^2 / (q - df)^2")
    axis.set_title("Choosing lam (one trial)")
    axis.legend(fontsize=7)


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
    parser.add_argument(
        "--plot", default="noisy_modes.png", help="where to save the figure (needs matplotlib); '' for none"
    )
    args = parser.parse_args()

    start = time.perf_counter()
    rows = study(args.levels, args.modes, args.trials, args.frequency_noise, args.seed)
    elapsed = time.perf_counter() - start
    print_table(rows)
    print(
        f"\n{args.trials} trials per row, seed {args.seed}, frequency noise {args.frequency_noise:.1%}, {elapsed:.1f} s"
    )
    if not args.plot:
        return
    try:
        plot(rows, args.plot)
    except ImportError:
        print("matplotlib is not installed: no plot (pip install 'cvxupdate[plot]')")
    else:
        print(f"plot saved to {args.plot}")


if __name__ == "__main__":
    main()
