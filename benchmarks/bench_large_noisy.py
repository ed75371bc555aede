"""The noisy case of ``bench_large.py`` alone: the Cramer-Rao bound and ``refine="ml"`` on its 10^5-DOF models.

For each (model, p) in one run: the floor of ``bench_large.py`` (one factorization
of ``K_dd`` and its solves; median of 3), the bound at the exact values
(``cu.crlb``, its time and the worst group's relative sd) and, for p <=
``--ml-max-p``, the maximum-likelihood refinement of the Guyan fit of the same
noisy modes as ``bench_large.py`` draws (its time and its ratio to the floor, its
error, error in bounds, chi-square per degree of freedom, eigensolutions). One
JSON line per case.

Run:  python benchmarks/bench_large_noisy.py [--n 1e5] [--groups 6 100] [--ml-max-p 6]
"""

from __future__ import annotations

import argparse
import json

import numpy as np
from bench_large import ML_MAX_P, NOISE, make_data, make_floor, make_model, noisy_copy, noisy_fit, timed

import cvxupdate as cu


def noisy_case(kind: str, n: float, p: int, ml_max_p: int) -> dict:
    """The bound and, for p <= ``ml_max_p``, the refinement, on one model."""
    model = make_model(kind, n, p)
    data, exact = make_data(model, 300, 10)
    noisy = noisy_copy(data)
    out: dict = {"kind": kind, "n": model.n_dof, "p": p}
    out["floor_s"] = timed(make_floor(model, data)[0], 3)[0]
    out["crlb_s"], _, bound = timed(lambda: cu.crlb(model, data, NOISE, theta=exact), 1)
    out["crlb_rel"] = float(bound.relative.max())
    if p <= ml_max_p:
        refine = lambda: cu.update(model, noisy, noise=NOISE, refine="ml")  # noqa: E731
        out.update(noisy_fit("noisy_ml", refine, exact, np.asarray(bound.bound)))
        out["noisy_ml_per_floor"] = out["noisy_ml_s"] / out["floor_s"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=float, default=1e5)
    parser.add_argument("--groups", type=int, nargs="+", default=[6, 100])
    parser.add_argument("--ml-max-p", type=int, default=ML_MAX_P)
    args = parser.parse_args()
    for p in args.groups:
        for kind in ("truss", "plate"):
            try:
                out = noisy_case(kind, args.n, p, args.ml_max_p)
            except cu.CvxUpdateError as exc:  # one case's failure is its row, not the end of the run
                out = {"kind": kind, "p": p, "error": f"{type(exc).__name__}: {str(exc)[:120]}"}
            print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
