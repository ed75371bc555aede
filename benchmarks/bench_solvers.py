"""The three solve paths on the paper's problem, against one another and SciPy.

Compares, in one run, on Kabe's 8-DOF problem with one simulated mode (the
Table 8 case where k6 < 0 without bounds):

- normal: Eq. (22), the baseline;
- lstsq: QR with column pivoting;
- cvxpy: unbounded, then with theta >= 0 (the compiled problem is cached, so
  repeated solves do not recompile); cvxpy-first: the first bounded solve in a
  fresh process (cvxpy already imported), compilation included;
- lsq_linear: scipy.optimize.lsq_linear with the same bounds (BVLS), a reference.

Each is timed as cvxupdate.solve on a prebuilt LinearSystem (build_system is
timed separately). It prints medians and the ratio to the normal-equation solve.

Run:  python benchmarks/bench_solvers.py [--repeat 200]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import subprocess
import sys

import numpy as np
from common import median_time
from scipy.optimize import lsq_linear

import cvxupdate as cu

FIRST_SOLVE = """
import time, cvxpy, cvxupdate as cu
kabe = cu.problems.kabe_8dof()
system = cu.build_system(kabe.model, kabe.simulated.select([0]))
start = time.perf_counter()
cu.solve(system, "cvxpy", bounds=(0, None))
print(time.perf_counter() - start)
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=200)
    args = parser.parse_args()
    kabe = cu.problems.kabe_8dof()
    data = kabe.simulated.select([0])
    system = cu.build_system(kabe.model, data)
    theta0 = kabe.model.nominal
    timings = {
        "build_system": median_time(lambda: cu.build_system(kabe.model, data), args.repeat),
        "normal": median_time(lambda: cu.solve(system, "normal"), args.repeat),
        "lstsq": median_time(lambda: cu.solve(system, "lstsq"), args.repeat),
        "cvxpy": median_time(lambda: cu.solve(system, "cvxpy"), args.repeat),
        "cvxpy theta>=0": median_time(lambda: cu.solve(system, "cvxpy", bounds=(0, None)), args.repeat),
        "lsq_linear theta>=0": median_time(
            lambda: lsq_linear(system.matrix, system.rhs, bounds=(-theta0, np.inf), method="bvls"), args.repeat
        ),
    }
    firsts = [
        float(subprocess.run([sys.executable, "-c", FIRST_SOLVE], capture_output=True, text=True, check=True).stdout)
        for _ in range(5)
    ]
    timings["cvxpy-first theta>=0"] = statistics.median(firsts)
    print(f"machine: {platform.machine()}, python {platform.python_version()}, repeat {args.repeat}")
    print(f"{'step':24}{'median ms':>11}{'/ normal':>10}")
    for name, seconds in timings.items():
        print(f"{name:24}{1e3 * seconds:>11.3f}{seconds / timings['normal']:>10.1f}")


if __name__ == "__main__":
    main()
