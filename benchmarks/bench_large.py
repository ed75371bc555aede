"""Large models: cvxupdate against the floor, the naive path and the sensitivity peer.

In one run, on the same models and data, for 3-D space trusses (booms of 200
square bays with tied tips, ``cu.problems.space_truss(..., tied=True)``) and
2-D plate-like lattices (``cu.problems.plate_lattice``, more fill) of 10^4 to
10^6 DOF, with r test DOFs, m measured modes and p groups, it reports median
wall times and peak memory of:

1. floor: one factorization of K_dd (fastest backend installed) plus the
   solves no method can avoid: m for Psi and min(r, p*m) for T^T (K_j Psi),
   in blocks of ``BLOCK_COLUMNS`` whose solutions are dropped (no storage);
2. cvxupdate: ``cu.update`` end to end (Guyan, L, the normal equations), with
   the default assembly (``"adjoint"`` when (p + 2) m < r / 2) and, where the
   adjoint needs fewer solves than r but the default does not choose it,
   ``assembly="adjoint"`` too; and the bounded cvxpy solve (theta in
   [0.5, 2] theta0) of the same system;
3. naive: the paper's path as written, dense T and every T^T K_j T formed
   (timed on 3 groups and scaled to p: each costs the same);
4. sensitivity: ``cvxupdate.methods.sensitivity``, to convergence for small p,
   and one evaluation otherwise (a shift-invert eigensolution of the 2m + 6
   lowest modes plus the sensitivities: the cost of an iteration without its
   rejected trial steps).

Each (model, p) runs in a fresh process, so that the peak memory (resident set
above the model and data, sampled every 2 ms) belongs to that case alone, with
NUMPY_MADVISE_HUGEPAGE=0 (see HUGE_PAGES_NOTE; ``--huge-pages`` keeps numpy's default).
Results go to stdout and, with --out, to a Markdown file.

Run:  python benchmarks/bench_large.py [--truss 1e4 1e5] [--plate 1e4 1e5]
      [--groups 6 100 1000] [--r 300] [--m 10] [--no-peer] [--out benchmarks/RESULTS.md]

The defaults (10^4 and 10^5 DOF, both models, p = 6, 100, 1000) took 9.4-11.1
minutes on the quiet 2-core box (CHOLMOD on OpenBLAS); ``--case truss 1e6 1000 --no-peer``
runs the million-DOF truss at p = 1000 alone.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
from common import transparent_huge_pages

import cvxupdate as cu
from cvxupdate._linalg.factorization import available_backends, factorize

HERE = Path(__file__).resolve().parent
BAYS, CELLS = 200, 3  # booms of 200 bays, 3 x 3 cells: lowest / largest eigenvalue ~ 1e-9
PEER_CONVERGED_MAX_P = 6  # the sensitivity peer runs to convergence for p <= this
PEER_ITERATIONS = 0  # and for larger p, max_iter=0: one evaluation (eigensolution + sensitivities)
NOISE_SHAPE, NOISE_FREQUENCY = 0.01, 0.001  # the noisy case: 1 % of each mode's peak on every entry, 0.1 % on each f
NOISE = cu.NoiseModel(frequency=NOISE_FREQUENCY, shapes=NOISE_SHAPE)  # the same, as the fits are told it
ML_MAX_P = 6  # the maximum-likelihood refinement of the noisy case runs for p <= this (--ml-max-p)


def make_model(kind: str, n: float, p: int) -> cu.ParameterizedModel:
    """The model of about n DOFs."""
    if kind == "truss":
        booms = max(1, round(n / (3 * (CELLS + 1) ** 2 * BAYS)))
        return cu.problems.space_truss(BAYS, CELLS, p, booms=booms, tied=True)
    return cu.problems.plate_lattice(max(2, round(np.sqrt(n / 2))), groups=p)


def make_data(model: cu.ParameterizedModel, r: int, m: int) -> tuple[cu.ModalData, np.ndarray]:
    """The exact model's m lowest modes at r test DOFs where they move (a sensor placement by amplitude)."""
    p = model.n_groups
    exact = model.nominal * (1.0 + 0.1 * np.sin(1.7 * np.arange(1, p + 1)))
    modes = cu.normal_modes(model.with_nominal(exact), n_modes=m)
    energy = np.sum(modes.shapes**2, axis=1)
    candidates = np.flatnonzero(energy > 1e-3 * energy.max())
    rng = np.random.default_rng(0)
    dofs = np.sort(rng.choice(candidates, size=min(r, candidates.size), replace=False))
    return modes.at_dofs(dofs), exact


class PeakMemory:
    """Peak resident memory above the level at entry, sampled every 2 ms (sees CHOLMOD and MKL too)."""

    def __enter__(self):
        self.page = os.sysconf("SC_PAGE_SIZE")
        self.base = self.peak = self._rss()
        self.running = True
        self.thread = threading.Thread(target=self._sample, daemon=True)
        self.thread.start()
        return self

    def _rss(self) -> int:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * self.page

    def _sample(self):
        while self.running:
            self.peak = max(self.peak, self._rss())
            time.sleep(0.002)

    def __exit__(self, *exc):
        self.running = False
        self.thread.join()
        self.peak = max(self.peak, self._rss())
        self.mib = (self.peak - self.base) / 2**20


def timed(function, repeat: int) -> tuple[float, float, object]:
    """Median seconds over ``repeat`` calls, the largest peak memory (MiB) and the last result."""
    times, peaks, result = [], [], None
    for _ in range(repeat):
        result = None
        with PeakMemory() as memory:
            start = time.perf_counter()
            result = function()
            times.append(time.perf_counter() - start)
        peaks.append(memory.mib)
    return statistics.median(times), max(peaks), result


def make_floor(model: cu.ParameterizedModel, data: cu.ModalData):
    """The floor (module notes, 1) as a callable, and the list its factorizations' peak memories go to."""
    dofs = data.dofs
    stiffness = model.stiffness()
    dependent = np.setdiff1d(np.arange(model.n_dof), dofs)
    k_dd = stiffness[dependent][:, dependent]
    k_da = stiffness[dependent][:, dofs]
    block = np.random.default_rng(1).standard_normal((dependent.size, min(dofs.size, model.n_groups * data.n_modes)))
    factor_peaks: list[float] = []  # the factorization's own peak memory, for peak / (factor + T)

    def floor():
        with PeakMemory() as memory:
            factor = factorize(k_dd)
        factor_peaks.append(memory.mib)
        # The solves alone: each block is solved and dropped, so storing the results is not charged.
        for _ in factor.solve_blocks(k_da @ data.shapes):
            pass
        for _ in factor.solve_blocks(block):
            pass

    return floor, factor_peaks


def run_case(
    kind: str,
    n: float,
    p: int,
    r: int,
    m: int,
    repeat: int,
    naive_max: float,
    peer: bool = True,
    exact_path: bool = True,
    noisy: bool = True,
    ml_max_p: int = ML_MAX_P,
) -> dict:
    model = make_model(kind, n, p)
    data, exact = make_data(model, r, m)
    dofs = data.dofs
    r = dofs.size
    out = {"kind": kind, "n": model.n_dof, "p": model.n_groups, "r": r, "m": m, "backend": available_backends()[0]}
    floor, factor_peaks = make_floor(model, data)
    out["floor_s"], out["floor_mib"], _ = timed(floor, repeat)
    out["factor_mib"] = max(factor_peaks)
    out["T_mib"] = 8 * model.n_dof * r / 2**20
    del floor  # and with it the floor's random block
    held: dict = {}  # what a timed call needs, dropped before the next one's memory is measured
    options: dict = {}  # what the update needs beyond the defaults (QR, or regularization when unidentifiable)
    solve_options: dict = {}  # and what the bounded cvxpy solve needs of those
    try:
        out["update_s"], out["update_mib"], result = timed(lambda: cu.update(model, data), repeat)
    except cu.SolverError as exc:
        # The normal equations refuse an ill-conditioned L^T L (and say to use QR): time that update.
        out["update_s"], out["update_mib"], result = timed(lambda: cu.update(model, data, method="lstsq"), repeat)
        out["method"] = "lstsq: " + str(exc).split(":")[1].split("after")[0].strip()
        options = {"method": "lstsq"}
    except cu.IdentifiabilityError as exc:
        # The data cannot determine every group: what a user does then is regularize toward the
        # nominal model (Tikhonov, lam by GCV; by QR, since groups the modes do not strain leave the
        # Gram matrix as ill-conditioned as lam is small); time that update end to end instead.
        out["update_s"], out["update_mib"], result = timed(
            lambda: cu.update(model, data, method="lstsq", regularization="tikhonov", lam="gcv"), repeat
        )
        out["regularized"] = f"Tikhonov by QR, lam = {result.lam:.3g} by GCV"
        options = solve_options = {"regularization": "tikhonov", "lam": result.lam}
        diagnosis = cu.check_identifiable(result.system, allow_rank_deficient=True)
        out["unidentifiable"] = (
            f"L has rank {diagnosis.rank} < {p}; {len(diagnosis.silent)} groups unstrained by the modes"
            if diagnosis.rank < p or diagnosis.silent
            else str(exc).split(";")[0][:100]
        )
    out["theta_err"] = float(np.abs(result.theta - exact).max())
    out["theta_rel_err"] = float(np.abs(result.theta / exact - 1).max())
    out["reduction_error"] = result.reduction_error
    held["system"] = result.system
    matrix = result.system.matrix
    del result
    if r / 2 <= (p + 2) * m < r:  # below r / 2 the default ("auto") already is the adjoint assembly
        out["adjoint_s"], out["adjoint_mib"], adjoint = timed(
            lambda: cu.update(model, data, assembly="adjoint", **options), repeat
        )
        out["adjoint_dL"] = float(np.abs(adjoint.system.matrix - matrix).max() / np.abs(matrix).max())
        del adjoint
    bounds = (0.5 * model.nominal, 2.0 * model.nominal)
    out["cvxpy_s"], _, bounded = timed(
        lambda: cu.solve(held["system"], "cvxpy", bounds=bounds, **solve_options), repeat
    )
    out["cvxpy_active"] = int(np.count_nonzero(bounded.active_bounds))
    out["cvxpy_theta_err"] = float(np.abs(bounded.theta - exact).max())
    del held["system"], bounded
    if exact_path:
        out.update(exact_path_case(model, data, exact, options, noisy, ml_max_p))
    if model.n_dof <= naive_max:
        out.update(naive(model, data, repeat))
    if peer:
        out.update(sensitivity(model, data, m, converge=p <= PEER_CONVERGED_MAX_P))
    return out


def noisy_copy(data: cu.ModalData, seed: int = 2) -> cu.ModalData:
    """The data with the noise of NOISE: NOISE_SHAPE times each mode's peak on every shape entry, NOISE_FREQUENCY
    (relative) on every frequency."""
    rng = np.random.default_rng(seed)
    peaks = np.abs(data.shapes).max(axis=0)
    shapes = data.shapes + NOISE_SHAPE * peaks * rng.standard_normal(data.shapes.shape)
    eigenvalues = data.eigenvalues * (1 + NOISE_FREQUENCY * rng.standard_normal(data.n_modes)) ** 2
    return cu.ModalData(shapes, eigenvalues, dofs=data.dofs)


def noisy_fit(label: str, fit, exact: np.ndarray, bound: np.ndarray) -> dict:
    """One fit of the noisy data: its time, largest relative error, largest error in Cramer-Rao bounds, the
    chi-square of its output error over the degrees of freedom, whether it warned that it is inconsistent (or
    that ``K(theta)`` has no modes at the estimate) and its eigensolutions (the refinement's)."""
    seconds, _, result = timed(fit, 1)
    chi2, dof = result.details.get("chi2"), result.details.get("chi2_dof")
    return {
        f"{label}_s": seconds,
        f"{label}_err": float(np.abs(result.theta / exact - 1).max()),
        f"{label}_z": float(np.abs((result.theta - exact) / bound).max()),
        f"{label}_chi2": None if chi2 is None else float(chi2 / dof),
        f"{label}_warns": any(
            "not consistent" in w or "not positive definite at the" in w or "no modes to compare" in w
            for w in result.warnings
        ),
        f"{label}_eigensolutions": result.details.get("n_eigensolutions"),
    }


def exact_path_case(
    model: cu.ParameterizedModel,
    data: cu.ModalData,
    exact: np.ndarray,
    options: dict,
    with_noise: bool = True,
    ml_max_p: int = ML_MAX_P,
) -> dict:
    """``reduction="dynamic"`` (the exact path) once, with exact and with noisy modes; Guyan's fit of the noisy
    ones, and, for p <= ``ml_max_p``, its maximum-likelihood refinement; each noisy fit told the noise (NOISE)
    and measured against the Cramer-Rao bound at the exact values."""
    out: dict = {}
    try:
        seconds, mib, result = timed(lambda: cu.update(model, data, reduction="dynamic"), 1)
    except cu.CvxUpdateError as exc:
        return {"exact_error": f"{type(exc).__name__}: {str(exc)[:120]}"}
    out.update(
        exact_s=seconds,
        exact_mib=mib,
        exact_theta_err=float(np.abs(result.theta / exact - 1).max()),
        exact_converged=bool(result.converged),
        exact_elimination=result.details["elimination"],  # the default's choice ("direct": no subspace)
        exact_steps=len(result.history),
        exact_subspace=int(result.details["subspace"][-1]) if "subspace" in result.details else 0,
        exact_outer=len(result.details.get("subspace", ())),
        exact_expansion=result.details.get("expansion_error"),
    )
    del result
    if not with_noise:
        return out
    noisy = noisy_copy(data)
    try:
        out["crlb_s"], _, bound = timed(lambda: cu.crlb(model, data, NOISE, theta=exact), 1)
        out["crlb_rel"] = float(bound.relative.max())
        sd = np.asarray(bound.bound)
        out.update(
            noisy_fit("noisy_exact", lambda: cu.update(model, noisy, reduction="dynamic", noise=NOISE), exact, sd)
        )
        out.update(noisy_fit("noisy_guyan", lambda: cu.update(model, noisy, noise=NOISE, **options), exact, sd))
        if model.n_groups <= ml_max_p:
            out.update(noisy_fit("noisy_ml", lambda: cu.update(model, noisy, noise=NOISE, refine="ml"), exact, sd))
    except cu.CvxUpdateError as exc:
        out["noisy_error"] = f"{type(exc).__name__}: {str(exc)[:120]}"
    return out


def naive(model: cu.ParameterizedModel, data: cu.ModalData, repeat: int) -> dict:
    """Dense T, every K_jR = T^T K_j T and M_R formed, then L_j = K_jR Phi (Eq. 12-15 as printed)."""
    sample = min(model.n_groups, 3)

    def transform_and_mass():
        reduction = cu.guyan(model, data.dofs)
        return reduction, reduction.apply(model.mass)

    t_base, mib, (reduction, _) = timed(transform_and_mass, 1)
    T = reduction.transform

    def some_groups():
        return [T.T @ (group @ T) @ data.shapes for group in model.groups[:sample]]

    t_groups, mib_groups, _ = timed(some_groups, 1)
    return {
        "naive_s": t_base + t_groups * model.n_groups / sample,
        "naive_sampled": sample < model.n_groups,
        "naive_mib": max(mib, mib_groups + 8 * T.size / 2**20),
    }


def sensitivity(model: cu.ParameterizedModel, data: cu.ModalData, m: int, converge: bool) -> dict:
    """The peer, once: to convergence (its defaults), or its first PEER_ITERATIONS iterations."""
    from cvxupdate.methods import sensitivity as peer

    options = {} if converge else {"max_iter": PEER_ITERATIONS}
    try:
        seconds, mib, result = timed(lambda: peer(model, data, **options), 1)
    except cu.CvxUpdateError:
        # The peer refuses what its data cannot identify (a rank-deficient sensitivity matrix):
        # time one eigensolution instead, a lower bound of one of its iterations.
        seconds, mib, _ = timed(lambda: cu.normal_modes(model, n_modes=2 * m + 6), 1)
        return {"sens_iter_s": seconds, "sens_lower_bound": True, "sens_mib": mib}
    iterations = max(1, len(result.history))
    out = {"sens_iter_s": seconds / iterations, "sens_mib": mib, "sens_evaluations": result.details["n_eigensolutions"]}
    if converge:
        out.update(sens_s=seconds, sens_iter=iterations, sens_status=result.status)
    else:
        out["sens_first"] = PEER_ITERATIONS
    return out


# ---- the parent: run the cases, print and write the table --------------------------------------

HUGE_PAGES_NOTE = (
    "numpy asks for transparent huge pages on large arrays (madvise); with this VM's THP setting "
    "(enabled=madvise, defrag=madvise) filling a fresh 2.2 GiB array took a median 5.2 s (0.6-20 s) with that advice "
    "and 1.1 s (1.0-3.2 s) without (benchmarks/bench_huge_pages.py), so the cases run with NUMPY_MADVISE_HUGEPAGE=0 "
    "unless --huge-pages is given"
)


def case_environment(args) -> dict:
    """The environment of each case's process: numpy's huge-page advice off unless asked for."""
    env = dict(os.environ)
    if not args.huge_pages:
        env["NUMPY_MADVISE_HUGEPAGE"] = "0"
    return env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--truss", type=float, nargs="*", default=[1e4, 1e5])
    parser.add_argument("--plate", type=float, nargs="*", default=[1e4, 1e5])
    parser.add_argument("--groups", type=int, nargs="+", default=[6, 100, 1000])
    parser.add_argument("--r", type=int, default=300)
    parser.add_argument("--m", type=int, default=10)
    parser.add_argument("--repeat", type=int, default=3, help="repeats below 5e5 DOF (1 above)")
    parser.add_argument("--naive-max", type=float, default=2e5, help="largest model the naive path runs on")
    parser.add_argument("--out", type=Path, default=None, help="write the Markdown results here")
    parser.add_argument("--case", nargs=3, help=argparse.SUPPRESS)
    parser.add_argument("--no-peer", action="store_true", help="skip the sensitivity peer")
    parser.add_argument("--no-exact", action="store_true", help="skip the exact path (reduction='dynamic')")
    parser.add_argument("--no-noisy", action="store_true", help="skip the exact path's noisy case")
    parser.add_argument(
        "--ml-max-p", type=int, default=ML_MAX_P, help="refine the noisy case by maximum likelihood for p <= this"
    )
    parser.add_argument(
        "--huge-pages",
        action="store_true",
        help="keep numpy's madvise(MADV_HUGEPAGE) on large arrays (off by default: see HUGE_PAGES_NOTE)",
    )
    args = parser.parse_args()
    if args.case:
        kind, n, p = args.case
        repeat = args.repeat if float(n) < 5e5 else 1
        case = run_case(
            kind,
            float(n),
            int(p),
            args.r,
            args.m,
            repeat,
            args.naive_max,
            not args.no_peer,
            not args.no_exact,
            not args.no_noisy,
            args.ml_max_p,
        )
        print(json.dumps(case))
        return
    started = time.perf_counter()
    load_before = os.getloadavg()[0]
    rows = []
    for kind, sizes in (("truss", args.truss), ("plate", args.plate)):
        for n in sizes:
            for p in args.groups:
                command = [sys.executable, __file__, "--case", kind, str(n), str(p), "--r", str(args.r)]
                command += ["--m", str(args.m), "--repeat", str(args.repeat), "--naive-max", str(args.naive_max)]
                command += ["--ml-max-p", str(args.ml_max_p)]
                if args.no_peer:
                    command.append("--no-peer")
                if args.no_exact:
                    command.append("--no-exact")
                if args.no_noisy:
                    command.append("--no-noisy")
                done = subprocess.run(command, capture_output=True, text=True, env=case_environment(args))
                if done.returncode != 0:
                    reason = done.stderr.strip().splitlines()[-1][:200] if done.stderr.strip() else "failed"
                    rows.append({"kind": kind, "n": int(n), "p": p, "error": reason})
                else:
                    rows.append(json.loads(done.stdout.strip().splitlines()[-1]))
                print(format_row(rows[-1]), flush=True)
    args.load = (load_before, os.getloadavg()[0])
    total = time.perf_counter() - started
    text = report(rows, args, total)
    print(text)
    if args.out:
        args.out.write_text(text)


COLUMNS = (
    "| model | DOFs | p | floor s | cvxupdate s | / floor | adjoint s | / floor | cvxpy bounded s "
    "| max theta err (unbounded, bounded) | naive s | naive / cvxupdate | sens. iteration s | / cvxupdate "
    "| sens. converged s (iter.) | peak MiB (factor, T) | peak / (factor + T) |"
)


def format_row(row: dict) -> str:
    if "error" in row:
        return f"| {row['kind']} | ~{row['n']:.0e} | {row['p']} | failed: {row['error']} |"

    def f(key, digits=3):
        value = row.get(key)
        return "-" if value is None else f"{value:.{digits}g}"

    ratio = row["update_s"] / row["floor_s"]
    adjoint = row.get("adjoint_s")
    adjoint_cell = "-" if adjoint is None else f"{adjoint:.3g}"
    adjoint_ratio = "-" if adjoint is None else f"{adjoint / row['floor_s']:.2f}"
    errors = f"{f('theta_err', 2)}, {f('cvxpy_theta_err', 2)} ({row.get('cvxpy_active', 0)} active)"
    naive_cell = f("naive_s") + (" (scaled)" if row.get("naive_sampled") else "")
    naive_ratio = "-" if "naive_s" not in row else f"{row['naive_s'] / row['update_s']:.1f}"
    if row.get("sens_lower_bound"):
        iteration = f"{f('sens_iter_s')} (eigensolution only)"
    elif "sens_first" in row:
        first = row["sens_first"]
        iteration = f"{f('sens_iter_s')} " + ("(one evaluation)" if first == 0 else f"(first {first} only)")
    else:
        iteration = f("sens_iter_s")
    sens_ratio = f"{row['sens_iter_s'] / row['update_s']:.2f}" if "sens_iter_s" in row else "-"
    converged = "-"
    if "sens_s" in row:
        status = "" if row.get("sens_status", "optimal") == "optimal" else f", {row['sens_status']}"
        converged = f"{row['sens_s']:.3g} ({row['sens_iter']}{status})"
    memory = row["update_mib"]
    multiple = memory / (row["factor_mib"] + row["T_mib"]) if row["factor_mib"] + row["T_mib"] > 0 else float("nan")
    label = row["kind"]
    if "unidentifiable" in row:
        label += f" ({row['unidentifiable']}; {row['regularized']})" if "regularized" in row else " (L and r only)"
    if "method" in row:
        label += f" (normal equations refused, {row['method']}; by QR)"

    return (
        f"| {label} | {row['n']:,} | {row['p']} | {f('floor_s')} | {f('update_s')} | {ratio:.2f} "
        f"| {adjoint_cell} | {adjoint_ratio} | {f('cvxpy_s')} | {errors} "
        f"| {naive_cell} | {naive_ratio} | {iteration} | {sens_ratio} | {converged} "
        f"| {memory:.0f} ({row['factor_mib']:.0f}, {row['T_mib']:.0f}) | {multiple:.1f} |"
    )


EXACT_COLUMNS = (
    "| model | DOFs | p | floor s | Guyan one shot s | Guyan max rel. theta err | Guyan reduction_error "
    "| exact path s | / floor | exact max rel. theta err | subspaces (size), or direct "
    "| noisy: exact err | noisy: Guyan err |"
)

NOISY_COLUMNS = (
    "| model | DOFs | p | CRLB s | CRLB max rel. sd | fit | s | max rel. theta err | max err / CRLB "
    "| chi2 / dof | warns |"
)
NOISY_FITS = (("noisy_guyan", "Guyan one shot"), ("noisy_exact", "exact path"), ("noisy_ml", "Guyan + refine='ml'"))


def format_noisy_rows(row: dict) -> list[str]:
    """The noisy case's fits, one line each, against the Cramer-Rao bound at the exact values."""
    head = f"| {row['kind']} | {row.get('n', 0):,} | {row['p']} "
    if "noisy_error" in row:
        return [head + f"| failed: {row['noisy_error']} |"]
    if "crlb_s" not in row:
        return []
    lines = []
    for key, label in NOISY_FITS:
        if f"{key}_s" not in row:
            continue
        chi2 = row[f"{key}_chi2"]
        lines.append(
            head + f"| {row['crlb_s']:.3g} | {row['crlb_rel']:.2g} | {label} | {row[f'{key}_s']:.3g} "
            f"| {row[f'{key}_err']:.2g} | {row[f'{key}_z']:.3g} | {'-' if chi2 is None else f'{chi2:.3g}'} "
            f"| {'yes' if row[f'{key}_warns'] else 'no'} |"
        )
    return lines


def format_exact_row(row: dict) -> str:
    head = f"| {row['kind']} | {row.get('n', 0):,} | {row['p']} "
    if "error" in row:
        return head + f"| failed: {row['error']} |"
    if "exact_error" in row:
        guyan = f"| {row['floor_s']:.3g} | {row['update_s']:.3g} | {row['theta_rel_err']:.2g} "
        return head + guyan + f"| - | {row['exact_error']} |"

    def g(key, digits=2):
        value = row.get(key)
        return "-" if value is None else f"{value:.{digits}g}"

    converged = "" if row.get("exact_converged") else " (not converged)"
    return (
        head + f"| {row['floor_s']:.3g} | {row['update_s']:.3g} | {g('theta_rel_err')} | {g('reduction_error')} "
        f"| {row['exact_s']:.3g} | {row['exact_s'] / row['floor_s']:.2f} | {g('exact_theta_err')}{converged} "
        f"| {_elimination_cell(row)} | {g('noisy_exact_err')} | {g('noisy_guyan_err')} |"
    )


def _elimination_cell(row: dict) -> str:
    """The exact path's subspaces (and the last one's size), or, where the default took the direct
    elimination (p >= r, a small model, or the fallback), its steps."""
    if row.get("exact_elimination") == "direct":
        return f"direct, {row['exact_steps']} steps"
    return f"{row['exact_outer']} ({row['exact_subspace']})"


def verdicts(rows: list[dict]) -> list[str]:
    good = [row for row in rows if "error" not in row and "unidentifiable" not in row]
    lines = []

    def holds(flag: bool) -> str:
        return "holds" if flag else "does not hold"

    for p, limit in ((6, 1.5), (1000, 2.0)):
        chosen = [row for row in good if row["p"] == p and row["n"] >= 9e4]
        if chosen:
            best = [min(row["update_s"], row.get("adjoint_s", np.inf)) / row["floor_s"] for row in chosen]
            auto = [row["update_s"] / row["floor_s"] for row in chosen]
            lines.append(
                f"- cvxupdate / floor <= {limit} for p = {p} from 10^5 DOF up: "
                f"{holds(max(best) <= limit)} with the fastest assembly (worst {max(best):.2f}); "
                f"default assembly worst {max(auto):.2f}."
            )
    big = [row for row in good if row["kind"] == "truss" and row["n"] >= 9e5 and row["p"] >= 999]
    if big:
        row = big[0]
        how = " (by QR: the normal equations refuse it)" if "method" in row else ""
        lines.append(
            f"- 10^6-DOF truss, r = {row['r']}, m = {row['m']}, p = {row['p']}, end to end{how}: holds, "
            f"{row['update_s']:.3g} s, peak {row['update_mib']:.0f} MiB above the model."
        )
    naive_rows = [row for row in good if "naive_s" in row and row["n"] >= 9e4 and row["p"] == 100]
    for row in naive_rows:
        speedup = row["naive_s"] / row["update_s"]
        lines.append(
            f"- >= 10x faster than naive at 10^5 DOF, p = 100 ({row['kind']}): {holds(speedup >= 10)} ({speedup:.1f}x)."
        )
    sens = [row for row in good if "sens_iter_s" in row]
    if sens:
        within = max(row["update_s"] / row["sens_iter_s"] for row in sens)
        note = " (against the eigensolution alone)" if any(row.get("sens_lower_bound") for row in sens) else ""
        lines.append(
            f"- within 2x of one sensitivity iteration{note}: {holds(within <= 2)} "
            f"(worst cvxupdate / iteration {within:.2f})."
        )
        converged = [row for row in sens if "sens_s" in row]
        if converged:
            worst = min(row["sens_s"] / row["update_s"] for row in converged)
            sizes = ", ".join(sorted({f"{row['kind']} {row['n']:,}" for row in converged}))
            lines.append(
                f"- >= 5x faster than a converged sensitivity update: {holds(worst >= 5)} "
                f"(worst {worst:.1f}x; run to convergence for p <= {PEER_CONVERGED_MAX_P}: {sizes})."
            )
    return lines


def cholmod_blas() -> str:
    """The BLAS library CHOLMOD runs on (the system's, not numpy's): its path as loaded in this process."""
    try:
        import sksparse.cholmod  # noqa: F401
    except ImportError:
        return "CHOLMOD not installed"
    with open("/proc/self/maps") as maps:
        paths = {line.split()[-1] for line in maps if "blas" in line.rsplit("/", 1)[-1] and "/" in line}
    system = sorted(path for path in paths if "site-packages" not in path)
    return ", ".join(os.path.realpath(path) for path in system) or "unknown"


def report(rows: list[dict], args, total: float) -> str:
    command = "python benchmarks/bench_large.py " + " ".join(sys.argv[1:])
    machine = (
        f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"factorization backends installed: {', '.join(available_backends())} (CHOLMOD's BLAS: {cholmod_blas()})"
    )
    lines = [
        "# Large models: measured",
        "",
        f"Command: `{command}` ({total / 60:.1f} min in all). Machine: {machine}, 24 GiB;",
        f"load average {args.load[0]:.2f} before the run and {args.load[1]:.2f} after it.",
        f"Transparent huge pages: {transparent_huge_pages()}; numpy's huge-page advice "
        + ("on (--huge-pages)." if args.huge_pages else "off (NUMPY_MADVISE_HUGEPAGE=0 in each case's process)."),
        f"r = {args.r} test DOFs, m = {args.m} modes. Floor, cvxupdate, adjoint and cvxpy: medians of "
        f"{args.repeat} runs below 5e5 DOF, one run above; the naive path and the peer run once.",
        "Peak memory is the resident set above the model and data during the call.",
        f"Huge pages: {HUGE_PAGES_NOTE}.",
        "",
        "- truss: `cu.problems.space_truss(200, 3, p, booms=b, tied=True)`, booms of 200 bays whose tips are",
        "  joined, so the 10 lowest modes move every boom; plate: `cu.problems.plate_lattice(nx, groups=p)`.",
        "- data: the m lowest modes of the model with theta = theta0 (1 + 0.1 sin(1.7 j)), at r DOFs drawn",
        "  where the modes move; max theta err is max |theta - theta_exact| (the Guyan reduction's error).",
        "- naive: dense T, every T^T K_j T formed, timed on 3 groups and scaled to p (each costs the same).",
        f"- sens.: `cvxupdate.methods.sensitivity`, to convergence for p <= {PEER_CONVERGED_MAX_P} (per iteration:",
        "  its time over its iterations, rejected trial steps included); for larger p one evaluation",
        f"  (`max_iter={PEER_ITERATIONS}`: a shift-invert eigensolution of 2m + 6 modes and the sensitivities); one",
        "  eigensolution where it refuses the case (a rank-deficient sensitivity matrix).",
        "",
        COLUMNS,
        "|" + "---|" * (COLUMNS.count("|") - 1),
        *[format_row(row) for row in rows],
        "",
        '## The exact path (`reduction="dynamic"`) beside the one-shot Guyan fit',
        "",
        "Exact modes, then the same modes with noise of 1 % of each mode's peak on every shape entry and 0.1 %",
        "on every frequency (seed 2); errors are max |theta / theta_exact - 1|; one run each.",
        "",
        EXACT_COLUMNS,
        "|" + "---|" * (EXACT_COLUMNS.count("|") - 1),
        *[format_exact_row(row) for row in rows if "exact_s" in row or "exact_error" in row],
        "",
        "## The noisy case against the Cramer-Rao bound",
        "",
        "The same noisy modes, every fit told the noise (`noise=cu.NoiseModel(frequency=0.001, shapes=0.01)`):",
        "max err / CRLB is max |theta_j - theta_exact,j| / sd_j with sd the bound at the exact values",
        "(`cu.crlb`; about 2-3 for an efficient estimator over p groups in one trial); chi2 / dof is the",
        "output-error cost at the estimate over its degrees of freedom (about 1 within the noise), and warns",
        "whether the result says that the noise model refutes it. The maximum-likelihood refinement runs for",
        f"p <= {args.ml_max_p} (`--ml-max-p`). One run each.",
        "",
        NOISY_COLUMNS,
        "|" + "---|" * (NOISY_COLUMNS.count("|") - 1),
        *[line for row in rows for line in format_noisy_rows(row)],
        "",
        "## Targets",
        "",
        *verdicts(rows),
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
