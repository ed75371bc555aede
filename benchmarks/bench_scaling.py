"""How close an update stays to the cost of one factorization of K_dd.

Compares, in one run on plane-truss lattices of growing size (12 groups,
40 test DOFs, 5 measured modes):

- floor: one sparse LU factorization of the dependent block K_dd plus the r
  solves for the Guyan columns (the least any Guyan TAM must do);
- guyan: cvxupdate.guyan (the floor plus assembling T);
- update: cvxupdate.update with method="normal" (reduction, L and r, solve).

It prints the median of --repeat runs of each and the ratio update / floor.

Run:  python benchmarks/bench_scaling.py [--sizes 40 80 160 320] [--repeat 5]
"""

from __future__ import annotations

import argparse
import platform

import numpy as np
import scipy.sparse.linalg as spla
from common import lattice, median_time, test_dofs

import cvxupdate as cu


def measure(nx: int, repeat: int) -> tuple[int, float, float, float]:
    """Median seconds of the floor, of guyan() and of update() on one lattice."""
    model = lattice(nx, nx // 4)
    exact = model.with_nominal(np.linspace(700.0, 1300.0, model.n_groups))
    dofs = test_dofs(model, 40)
    data = cu.normal_modes(exact, n_modes=5).at_dofs(dofs)
    stiffness = model.stiffness()
    dependent = np.setdiff1d(np.arange(model.n_dof), dofs)

    def floor():
        k_dd = stiffness[dependent][:, dependent].tocsc()
        k_da = stiffness[dependent][:, dofs].toarray()
        spla.splu(k_dd).solve(k_da)

    return (
        model.n_dof,
        median_time(floor, repeat),
        median_time(lambda: cu.guyan(model, dofs), repeat),
        median_time(lambda: cu.update(model, data), repeat),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[40, 80, 160, 320])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, python {platform.python_version()}")
    print(f"{'n_dof':>8} {'floor s':>9} {'guyan s':>9} {'update s':>9} {'update/floor':>13}")
    for nx in args.sizes:
        n_dof, t_floor, t_guyan, t_update = measure(nx, args.repeat)
        print(f"{n_dof:>8} {t_floor:>9.4f} {t_guyan:>9.4f} {t_update:>9.4f} {t_update / t_floor:>13.2f}")


if __name__ == "__main__":
    main()
