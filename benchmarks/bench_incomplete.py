"""Reductions and paths for incomplete test DOFs: accuracy and cost, in one run.

On plane-truss lattices of growing size (12 groups, 40 test DOFs, 5 exact
measured modes), times and compares:

- the reductions alone: guyan, irs, serep (as many modes as test DOFs);
- the updates: one-shot Guyan (the paper's), one-shot and iterated IRS,
  iterated SEREP, and the modal dynamic residual, from nominal values that
  are 0-30 % off the exact ones;

printing the median of --repeat runs, each as a ratio to one-shot Guyan, and
each update's largest relative parameter error against the exact values (or
the error that stopped it: an iterated TAM can diverge).

Run:  python benchmarks/bench_incomplete.py [--sizes 40 80 160] [--repeat 3]
"""

from __future__ import annotations

import argparse
import platform

import numpy as np
from common import lattice, median_time, test_dofs

import cvxupdate as cu

REDUCTIONS = {"guyan": cu.guyan, "irs": cu.irs, "serep": cu.serep}
UPDATES = {
    "Guyan, one shot": {"reduction": "guyan"},
    "IRS, one shot": {"reduction": "irs"},
    "IRS, iterated": {"reduction": "irs", "iterate": True},
    "SEREP, iterated": {"reduction": "serep", "iterate": True},
    "dynamic residual": {"method": "dynamic-residual"},
}


def measure(nx: int, repeat: int) -> tuple[int, dict[str, float], dict[str, tuple[float, float, int] | str]]:
    """Median seconds of each reduction, and (seconds, error, fits or steps) of each update."""
    model = lattice(nx, nx // 4)
    exact_theta = np.linspace(700.0, 1300.0, model.n_groups)
    dofs = test_dofs(model, 40)
    data = cu.normal_modes(model.with_nominal(exact_theta), n_modes=5).at_dofs(dofs)
    reductions = {name: median_time(lambda f=f: f(model, dofs), repeat) for name, f in REDUCTIONS.items()}
    updates: dict[str, tuple[float, float, int] | str] = {}
    for label, options in UPDATES.items():
        try:
            res = cu.update(model, data, **options)
        except cu.CvxUpdateError as exc:
            updates[label] = f"failed: {type(exc).__name__} ({str(exc)[:60]}...)"
            continue
        seconds = median_time(lambda options=options: cu.update(model, data, **options), repeat, warmup=False)
        updates[label] = (seconds, float(np.max(np.abs(res.theta / exact_theta - 1))), max(len(res.history), 1))
    return model.n_dof, reductions, updates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[40, 80, 160])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, python {platform.python_version()}")
    for nx in args.sizes:
        n_dof, reductions, updates = measure(nx, args.repeat)
        base_reduction = reductions["guyan"]
        base_update = updates["Guyan, one shot"][0]
        print(f"\n{n_dof} DOFs")
        print(f"  {'reduction':18}{'median s':>10}{'/ guyan':>9}")
        for name, seconds in reductions.items():
            print(f"  {name:18}{seconds:>10.4f}{seconds / base_reduction:>9.1f}")
        print(f"  {'update':18}{'median s':>10}{'/ guyan':>9}{'max rel err':>13}{'fits/steps':>12}")
        for label, outcome in updates.items():
            if isinstance(outcome, str):
                print(f"  {label:18}{outcome}")
                continue
            seconds, error, steps = outcome
            print(f"  {label:18}{seconds:>10.4f}{seconds / base_update:>9.1f}{error:>13.2e}{steps:>12d}")


if __name__ == "__main__":
    main()
