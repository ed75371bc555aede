"""Reproduce the paper's tables (the same report as `cvxupdate paper`).

Run:  python examples/reproduce_paper.py [--method normal|lstsq|cvxpy]

Every printed cell of Tables 1, 2, 6-11 is set beside the computed value, with
the largest deviation per table, then the one-mode fit of Table 8 (k6 = -2.5)
is solved again with the bound theta >= 0.
"""

import argparse

import cvxupdate as cu
from cvxupdate import paper


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--method", choices=cu.METHODS, default="normal")
    args = parser.parse_args()

    tables = paper.reproduce(method=args.method)
    cases = paper.bounded_comparison()
    print(paper.format_report(tables, cases), end="")

    # The same bounded fit by hand, through the public API:
    kabe = cu.problems.kabe_8dof()
    one_mode = kabe.simulated.select([0])
    free = cu.update(kabe.model, one_mode)
    bounded = cu.update(kabe.model, one_mode, method="cvxpy", bounds=(0, None))
    print(f"\nk6 unbounded: {free.theta[5]:.3f}   k6 with theta >= 0: {bounded.theta[5]:.3f}")
    print(f"solver: {bounded.message}")


if __name__ == "__main__":
    main()
