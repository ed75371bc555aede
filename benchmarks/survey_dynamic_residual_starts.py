"""How often the dynamic residual misses the exact values, from one start and from its default starts.

Draws generated spring networks and plane trusses (the hypothesis generators of
``tests/strategies.py``: one to five groups, exact values a factor
0.5-2 off the nominal ones), each measured at a random subset of its DOFs
with 1-3 exact modes, keeps the cases whose dynamic-residual Jacobian has
full rank at the nominal values, and runs ``cu.methods.dynamic_residual``
with ``starts=("nominal",)`` and with the default starts. Each miss (largest
relative error above 1e-5) is classed as: another exact fit (the updated
model reproduces the measured modes: the data cannot tell the values apart),
reported (not converged, or a warning that the problem is not convex), or
silent. Deterministic for a given --seed and source tree.

Run:  python benchmarks/survey_dynamic_residual_starts.py [--cases 300] [--seed 0]
"""

from __future__ import annotations

import argparse
import collections
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))  # the repository root: tests is a package

from hypothesis import HealthCheck, Phase, given, seed, settings
from hypothesis import strategies as st

import cvxupdate as cu
import tests.conftest  # noqa: F401  (the suite's pinned profile and imports)
from tests.reduction.test_properties import reproduces
from tests.strategies import measured


def classify(res, structure, data) -> str:
    error = np.abs(res.theta - structure.exact_theta).max() / np.abs(structure.exact_theta).max()
    if error <= 1e-5:
        return "exact"
    if reproduces(res.model, data):
        return "another exact fit"
    if not res.converged or any("not convex" in note for note in res.warnings):
        return "reported"
    return "silent"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    tally = {"one start": collections.Counter(), "default starts": collections.Counter()}

    @seed(args.seed)
    @settings(
        derandomize=False, database=None, max_examples=args.cases, phases=[Phase.generate],
        suppress_health_check=list(HealthCheck),
    )  # fmt: skip
    @given(measured(), st.integers(1, 3))
    def case(drawn, n_modes):
        structure, dofs = drawn
        exact = structure.model.with_nominal(structure.exact_theta)
        data = cu.normal_modes(exact, n_modes=min(n_modes, dofs.size)).at_dofs(dofs)
        try:
            cu.expand_dynamic(exact, data)
            if not cu.identifiability(structure.model, data, method="dynamic-residual").identifiable:
                return
            bounds = (0.01 * structure.model.nominal, None)
            for label, starts in (("one start", ("nominal",)), ("default starts", None)):
                options = {} if starts is None else {"starts": starts}
                res = cu.methods.dynamic_residual(structure.model, data, bounds=bounds, **options)
                tally[label][classify(res, structure, data)] += 1
        except (cu.ReductionError, cu.DataError, cu.IdentifiabilityError):
            return

    case()
    for label, counts in tally.items():
        total = sum(counts.values())
        print(f"{label}: {total} cases, " + ", ".join(f"{name} {counts[name]}" for name in sorted(counts)))


if __name__ == "__main__":
    main()
