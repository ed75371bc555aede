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

With ``--crlb`` it runs instead the accuracy study of issue 16: per spring and
per method (LS, B, Tik as above; ML: the maximum-likelihood refinement
``cu.update(..., refine="ml", noise=..., bounds=cu.bounds.physical())``;
Sens: the sensitivity peer ``cu.methods.sensitivity`` with theta >= 0 and its
shape residuals weighted by the noise ratio) it reports RMSE / CRLB (the
Cramer-Rao bound of ``cu.crlb`` at the exact values), the 99th percentile of
|error| / CRLB, the share of physically realizable results, the reported
standard error (``result.standard_errors``: the sandwich form for LS and B, the
solver's for Tik, the bound at the solution for ML; Sens reports none) over
the empirical spread, and the time per trial. The full study
(shape noise 1, 3, 10 %; frequency noise 0.1, 0.5 %; m = 1, 2, 3, 8; 200
trials) takes tens of minutes; tests/test_examples.py runs it with 3 trials
of one configuration.

Run:  python examples/noisy_modes.py [--trials 300] [--seed 0] [--plot noisy_modes.png]
      python examples/noisy_modes.py --crlb [--trials 200] [--plot noisy_modes_crlb.png]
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


#: The methods of the --crlb study, in its column order.
CRLB_METHODS = ("LS", "B", "Tik", "ML", "Sens")


def crlb_fit(key: str, model: cu.ParameterizedModel, data: cu.ModalData, noise: cu.NoiseModel, weight: float):
    """One fit of the --crlb study: (result, seconds); LS and B are timed without the noise model."""
    physical = cu.bounds.physical()
    start = time.perf_counter()
    if key == "LS":
        result = cu.update(model, data)
    elif key == "B":
        result = cu.update(model, data, method="cvxpy", bounds=physical)
    elif key == "Tik":
        result = cu.update(model, data, regularization="tikhonov", lam="gcv")
    elif key == "ML":
        result = cu.update(model, data, refine="ml", noise=noise, bounds=physical)
    else:
        result = cu.methods.sensitivity(model, data, bounds=physical, shape_weight=weight)
    seconds = time.perf_counter() - start
    if key in ("LS", "B"):  # the standard errors under the noise model (the sandwich form), untimed
        result = cu.update(model, data, noise=noise, **({"method": "cvxpy", "bounds": physical} if key == "B" else {}))
    return result, seconds


def crlb_study(levels, frequency_noises, mode_counts, trials, seed):
    """The per-spring accuracy of every method against the Cramer-Rao bound (issue 16)."""
    kabe = cu.problems.kabe_8dof()
    exact = kabe.exact_theta
    modes = kabe.exact_modes(max(mode_counts))
    rng = np.random.default_rng(seed)
    rows = []
    for frequency_noise in frequency_noises:
        for level in levels:
            for m in mode_counts:
                data0 = modes.select(list(range(m)))
                noise = cu.NoiseModel(frequency=frequency_noise, shapes=level)
                bound = cu.crlb(kabe.model, data0, noise, theta=exact).bound
                # the sensitivity peer's shapes are unit-norm: weigh them against its relative eigenvalue residuals
                unit_sd = level * np.mean(np.abs(data0.shapes).max(axis=0) / np.linalg.norm(data0.shapes, axis=0))
                weight = 2.0 * frequency_noise / unit_sd
                estimates = {key: [] for key in CRLB_METHODS}
                reported = {key: [] for key in CRLB_METHODS}
                seconds = dict.fromkeys(CRLB_METHODS, 0.0)
                failures = dict.fromkeys(CRLB_METHODS, 0)
                for _ in range(trials):
                    data = perturb(data0, level, frequency_noise, rng)
                    for key in CRLB_METHODS:
                        try:
                            result, elapsed = crlb_fit(key, kabe.model, data, noise, weight)
                        except cu.CvxUpdateError:
                            failures[key] += 1
                            continue
                        estimates[key].append(result.theta)
                        seconds[key] += elapsed
                        if result.standard_errors is not None:
                            reported[key].append(result.standard_errors)
                row = {"level": level, "frequency": frequency_noise, "modes": m, "bound": bound / exact, "methods": {}}
                for key in CRLB_METHODS:
                    done = len(estimates[key])
                    if done == 0:
                        continue
                    theta = np.array(estimates[key])
                    error = np.abs(theta - exact)
                    spread = theta.std(axis=0, ddof=1) if done > 1 else np.full(exact.size, np.nan)
                    with np.errstate(divide="ignore", invalid="ignore"):
                        rep = np.mean(reported[key], axis=0) / spread if reported[key] else np.full(exact.size, np.nan)
                    row["methods"][key] = {
                        "rmse": np.sqrt(np.mean(error**2, axis=0)) / bound,
                        "p99": np.percentile(error, 99, axis=0) / bound,
                        "realizable": float(np.mean(np.all(theta >= 0, axis=1))),
                        "reported": rep,
                        "ms": 1e3 * seconds[key] / done,
                        "trials": done,
                        "failures": failures[key],
                    }
                rows.append(row)
    return rows


def _numbers(values, digits=2, width=6) -> str:
    return " ".join(f"{v:>{width}.{digits}f}" if np.isfinite(v) else f"{'-':>{width}}" for v in values)


def print_crlb_table(rows) -> None:
    """One block per configuration: the bound, then one line per method (six springs per quantity)."""
    springs = "     k1     k2     k3     k4     k5     k6"
    for row in rows:
        print(
            f"\nshape noise {row['level']:.0%}, frequency noise {row['frequency']:.1%}, m = {row['modes']}: "
            f"CRLB sd / exact, %: {_numbers(100 * row['bound'], 1)}"
        )
        titles = ("RMSE / CRLB", "99th pct |error| / CRLB", "reported sd / empirical sd")
        print(f"{'':6}|" + " |".join(f"{t:^42}" for t in titles) + " | realizable | ms/trial")
        print(f"{'':6}|{springs} |{springs} |{springs} |            |")
        for key, cells in row["methods"].items():
            note = f"  ({cells['failures']} failed)" if cells["failures"] else ""
            print(
                f"{key:<6}|{_numbers(cells['rmse'])} |{_numbers(cells['p99'])} |{_numbers(cells['reported'])} |"
                f" {cells['realizable']:>9.0%} | {cells['ms']:8.1f}{note}"
            )


def plot_crlb(rows, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(15, 4.8))
    labels = [f"{r['level']:.0%}/{r['frequency']:.1%}/m={r['modes']}" for r in rows]
    x = np.arange(len(rows))
    for index, key in enumerate(CRLB_METHODS):
        worst = [np.nanmax(r["methods"][key]["rmse"]) if key in r["methods"] else np.nan for r in rows]
        axes[0].semilogy(x, worst, "osd^v"[index] + "-", label=key)
        if key != "Sens":  # the sensitivity peer reports no uncertainty
            cells = [r["methods"].get(key) for r in rows]
            ratio = [np.max(np.abs(np.log(c["reported"]))) if c else np.nan for c in cells]
            axes[1].semilogy(x, np.exp(ratio), "osd^v"[index] + "-", label=key)
    axes[0].axhline(1.2, color="k", linestyle=":", label="target 1.2")
    axes[0].set(ylabel="largest RMSE / CRLB over the six springs")
    axes[0].set_title("Accuracy against the Cramer-Rao bound")
    axes[1].axhline(1.2, color="k", linestyle=":", label="within 20 %")
    axes[1].set(ylabel="worst reported sd / empirical sd (or its inverse)")
    axes[1].set_title("Reported uncertainty against the spread")
    for axis in axes:
        axis.set_xticks(x, labels, rotation=90, fontsize=6)
        axis.legend(fontsize=7)
    fig.suptitle("Kabe's 8-DOF problem: shape noise / frequency noise / modes")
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
    parser.add_argument(
        "--plot", default="noisy_modes.png", help="where to save the figure (needs matplotlib); '' for none"
    )
    parser.add_argument("--crlb", action="store_true", help="run the per-spring accuracy study against the CRLB")
    parser.add_argument(
        "--frequency-noises",
        type=float,
        nargs="+",
        default=[0.001, 0.005],
        help="--crlb: the relative frequency noise levels (default 0.1%% and 0.5%%)",
    )
    args = parser.parse_args()

    if args.crlb:
        run_crlb_study(args)
        return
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


def run_crlb_study(args) -> None:
    modes = args.modes if args.modes != [1, 2, 3] else [1, 2, 3, 8]
    start = time.perf_counter()
    rows = crlb_study(args.levels, args.frequency_noises, modes, args.trials, args.seed)
    elapsed = time.perf_counter() - start
    print_crlb_table(rows)
    print(f"\n{args.trials} trials per configuration, seed {args.seed}, {elapsed:.1f} s")
    if args.plot:
        path = args.plot if args.plot != "noisy_modes.png" else "noisy_modes_crlb.png"
        try:
            plot_crlb(rows, path)
        except ImportError:
            print("matplotlib is not installed: no plot (pip install 'cvxupdate[plot]')")
        else:
            print(f"plot saved to {path}")


if __name__ == "__main__":
    main()
