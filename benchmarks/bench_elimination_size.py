"""Which elimination is faster by model size: the exact path's subspace and direct eliminations, in one run.

The exact path (``cu.update(model, data, reduction="dynamic")``) eliminates the
unmeasured DOFs either in a Galerkin subspace grown with one factorization of
``K_dd`` (``elimination="subspace"``) or by one factorization of ``K_dd -
lambda_i M_dd`` per mode and evaluation (``elimination="direct"``). The
direct elimination's cost is its factorizations, which are cheap on small
models; the subspace's is its growths' dense work and solves. This benchmark
times both on models of increasing size, so that ``elimination="auto"`` can
choose by size as well as by the number of groups:

- models: ``bench_large.py``'s plate (``cu.problems.plate_lattice(nx, groups=p)``)
  and a single boom of its truss shortened to ``n / 48`` bays
  (``cu.problems.space_truss(bays, 3, p)``);
- data: ``bench_large.make_data`` (the m = 10 lowest modes of theta = theta0 (1 +
  0.1 sin(1.7 j)) at r test DOFs where they move, r = min(300, n / 10)), exact and
  with ``bench_large.noisy_copy``'s noise (1 % of each mode's peak on every
  shape entry, 0.1 % on each frequency);
- for each elimination, one run per case (the two alternate which runs first
  from one case to the next): its time, the largest relative theta error
  against the exact values, the steps, whether it says it converged, and the
  largest relative Gauss-Newton step of the exact Jacobian at its result (zero
  at a stationary point: with noisy data the error against theta is the data's,
  this is the solver's); then the subspace's time over the direct's;
- with ``--auto``, also the default (``elimination="auto"``: its first choice,
  and the direct elimination after a subspace run that did not converge): its
  time, error, whether it converged and which elimination its result came from.

Run:  NUMPY_MADVISE_HUGEPAGE=0 python benchmarks/bench_elimination_size.py [--dofs 1e3 3e3 1e4 3e4]
      [--groups 6 30] [--models plate truss] [--data exact noisy] [--auto]
"""

from __future__ import annotations

import argparse
import platform
import time
import warnings

import numpy as np
from bench_large import cholmod_blas, make_data, noisy_copy
from bench_noisy_subspace import exact_step

import cvxupdate as cu
from cvxupdate.updating._direct_condensation import _DirectCondensation
from cvxupdate.updating._dynamic_condensation import choose_elimination

ELIMINATIONS = ("subspace", "direct")
MODES = 10


def make_model(kind: str, n: float, p: int) -> cu.ParameterizedModel:
    """The plate or a truss boom of about ``n`` DOFs."""
    if kind == "plate":
        return cu.problems.plate_lattice(max(2, round(np.sqrt(n / 2))), groups=p)
    return cu.problems.space_truss(max(p, round(n / 48)), 3, p)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dofs", type=float, nargs="+", default=[1e3, 3e3, 1e4, 3e4])
    parser.add_argument("--groups", type=int, nargs="+", default=[6, 30])
    parser.add_argument("--models", nargs="+", choices=("plate", "truss"), default=["plate", "truss"])
    parser.add_argument("--data", nargs="+", choices=("exact", "noisy"), default=["exact", "noisy"])
    parser.add_argument("--auto", action="store_true", help="time elimination='auto' (the default) too")
    args = parser.parse_args()
    print(f"{platform.machine()}, Python {platform.python_version()}, cvxupdate {cu.__version__}")
    print(f"CHOLMOD's BLAS: {cholmod_blas()}\n")
    print(
        "| model | DOFs | p | r | data | auto | subspace s | err | steps | conv. | exact GN step "
        "| direct s | err | steps | conv. | exact GN step | subspace / direct |"
        + (" auto s | err | conv. | ran |" if args.auto else "")
    )
    print("|---" * (17 + 4 * args.auto) + "|")
    order = list(ELIMINATIONS) + (["auto"] if args.auto else [])
    for kind in args.models:
        for dofs in args.dofs:
            for groups in args.groups:
                model = make_model(kind, dofs, groups)
                data, exact = make_data(model, min(300, round(dofs / 10)), MODES)
                for label, measured in (("exact", data), ("noisy", noisy_copy(data))):
                    if label not in args.data:
                        continue
                    problem = _DirectCondensation(model, measured, "auto")
                    cells = {}
                    for elimination in order:
                        with warnings.catch_warnings():
                            warnings.simplefilter("ignore")
                            start = time.perf_counter()
                            result = cu.update(model, measured, reduction="dynamic", elimination=elimination)
                            elapsed = time.perf_counter() - start
                        error = np.abs(result.theta / exact - 1).max()
                        step = exact_step(problem, result.theta)
                        converged = "yes" if result.converged else "no"
                        cells[elimination] = (
                            elapsed,
                            f"{elapsed:.3g} | {error:.2g} | {len(result.history)} | {converged} | {step:.1e}"
                            if elimination != "auto"
                            else f"{elapsed:.3g} | {error:.2g} | {converged} | {result.details['elimination']}",
                        )
                    order[:2] = order[1::-1]
                    auto = choose_elimination("auto", model.n_groups, measured.n_rows, model.n_dof - measured.n_rows)
                    ratio = cells["subspace"][0] / cells["direct"][0]
                    print(
                        f"| {kind} | {model.n_dof:,} | {model.n_groups} | {measured.n_rows} | {label} | {auto} "
                        f"| {cells['subspace'][1]} | {cells['direct'][1]} | {ratio:.2f} |"
                        + (f" {cells['auto'][1]} |" if args.auto else ""),
                        flush=True,
                    )


if __name__ == "__main__":
    main()
