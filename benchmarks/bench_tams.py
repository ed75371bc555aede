"""The test-analysis models on the large-model benchmark's models: why IRS is not more accurate than Guyan there.

On ``bench_large``'s 9,600-DOF truss (or its plate, ``--kind plate``) (r = 300 test DOFs, m = 10 exact modes,
p groups) each TAM is built from the *exact* model, so that only its
reduction error is left, and measured three ways:

- eigenvalue error: the largest relative error of the TAM's m lowest
  eigenvalues against the exact ones;
- equation error: the largest ``||(K_R - lambda_i M_R) phi_i|| / ||K_R phi_i||``
  of the measured modes in that TAM, the error the fit of ``L s = r`` sees
  at the true parameters (zero for a TAM without reduction error);
- the update: one-shot and iterated fits from the nominal model, with their
  largest relative theta error and time, beside the exact path
  (``reduction="dynamic"``).

All in one run, on one model. Run:
``python benchmarks/bench_tams.py [--kind truss] [--n 1e4] [--groups 6] [--max-iter 20] [--residual]``
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np
import scipy.linalg
from bench_large import make_data, make_model

import cvxupdate as cu
from cvxupdate._linalg.factorization import available_backends


def tam_errors(model: cu.ParameterizedModel, data: cu.ModalData, name: str) -> tuple[float, float]:
    """(eigenvalue error, equation error) of the named TAM built from ``model`` (the exact one)."""
    dofs = data.model_dofs(model.n_dof)
    reduction = cu.reduction.resolve_reduction(name, model, dofs, n_measured=data.n_modes)
    t = reduction.dense_transform()
    k_r = t.T @ (model.stiffness() @ t)
    m_r = t.T @ (model.mass @ t)
    try:
        values = scipy.linalg.eigh(k_r, m_r, eigvals_only=True, subset_by_index=[0, data.n_modes - 1])
        eigen = float(np.max(np.abs(values / data.eigenvalues - 1)))
    except np.linalg.LinAlgError:  # SEREP with k < r: M_R has rank k; its k eigenvalues are exact by construction
        eigen = float("nan")
    shapes = t[dofs] @ data.shapes  # the identity for Guyan and IRS; SEREP's projector onto its k modes
    residual = k_r @ shapes - (m_r @ shapes) * data.eigenvalues
    equation = float(np.max(np.linalg.norm(residual, axis=0) / np.linalg.norm(k_r @ shapes, axis=0)))
    return eigen, equation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", choices=("truss", "plate"), default="truss")
    parser.add_argument("--n", type=float, default=1e4)
    parser.add_argument("--groups", type=int, default=6)
    parser.add_argument("--max-iter", type=int, default=20)
    parser.add_argument("--residual", action="store_true", help='also method="dynamic-residual" (slow)')
    args = parser.parse_args()
    model = make_model(args.kind, args.n, args.groups)
    data, exact = make_data(model, 300, 10)
    true_model = model.with_nominal(exact)
    print(
        f"{args.kind}, {model.n_dof:,} DOFs, p = {model.n_groups}, r = {data.dofs.size}, m = {data.n_modes}; "
        f"{platform.machine()}, {platform.python_version()}, backends {available_backends()}"
    )
    print("\n| TAM (built from the exact model) | eigenvalue error | equation error |\n|---|---|---|")
    for name in ("guyan", "irs", "serep"):
        try:
            eigen, equation = tam_errors(true_model, data, name)
            print(f"| {name} | {eigen:.2g} | {equation:.2g} |")
        except cu.CvxUpdateError as exc:
            print(f"| {name} | {type(exc).__name__}: {str(exc)[:80]} | - |")
    print("\n| update from the nominal model | s | / Guyan one shot | max rel. theta err | note |")
    print("|---|---|---|---|---|")
    cases = {
        "Guyan, one shot": {},
        "IRS, one shot": {"reduction": "irs"},
        "SEREP, one shot": {"reduction": "serep"},
        "Guyan, iterated": {"iterate": True},
        "IRS, iterated": {"reduction": "irs", "iterate": True},
        "SEREP, iterated": {"reduction": "serep", "iterate": True},
        "exact path": {"reduction": "dynamic"},
    }
    if args.residual:
        cases["dynamic residual"] = {"method": "dynamic-residual"}
    base = None
    for label, options in cases.items():
        if options.get("iterate"):
            options = {**options, "max_iter": args.max_iter}
        start = time.perf_counter()
        try:
            res = cu.update(model, data, **options)
        except cu.CvxUpdateError as exc:
            print(f"| {label} | {time.perf_counter() - start:.3g} | - | - | {type(exc).__name__}: {str(exc)[:90]} |")
            continue
        seconds = time.perf_counter() - start
        base = base or seconds
        error = float(np.max(np.abs(res.theta / exact - 1)))
        note = f"{res.status}, {len(res.history)} fit(s)" if options.get("iterate") else res.status
        if res.method == "dynamic-condensation" and label != "exact path":
            note += ", fell back to the exact path"
        print(f"| {label} | {seconds:.3g} | {seconds / base:.2f} | {error:.2g} | {note} |", flush=True)


if __name__ == "__main__":
    main()
