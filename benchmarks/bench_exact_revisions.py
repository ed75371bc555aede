"""The exact path for incomplete DOFs at several revisions of cvxupdate, in one run, against one floor.

A change to the exact path (``cu.update(model, data, reduction="dynamic")``) is
judged by its time over the floor and its error, before and after, on the cases
of ``bench_large.py`` (r = 300 test DOFs, m = 10 exact modes, theta = theta0 (1 +
0.1 sin(1.7 j)); ``--test-dofs`` another r): this box's speed varies between runs by more than most changes
save, so every revision runs here, in turn, one process per run (imported from
the source trees given), with the floor (``bench_large.make_floor``: one
factorization of ``K_dd`` and its right-hand sides; median of 3) from the last
tree. Printed: one Markdown row per case with every revision's time, its ratio
to the floor, the largest relative theta error, the steps and the subspaces
(and whether the subspace stopped at the memory limit), and the peak resident
memory above the model and data during the call (``bench_large.PeakMemory``).
The BLAS that CHOLMOD runs on is printed last: on Debian's reference BLAS
(``libsuitesparse-dev`` without ``libopenblas0-pthread``) the floor was 1.2-4.4
times slower on these cases (the plates the most), and the ratios smaller than on an
optimized BLAS.

Run:  python benchmarks/bench_exact_revisions.py BEFORE_TREE AFTER_TREE [MORE_TREES ...] [--repeat 1]
      [--case truss:100 ...] [--dofs 1e6] [--max-iter 1] [--test-dofs 60]
      (a tree is a checkout's root, e.g. made by ``git worktree add /tmp/before <rev>``)
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

CASES = (("truss", 6), ("plate", 6), ("truss", 100), ("plate", 100))

CHILD = r"""
import json, sys, time, warnings
import numpy as np
sys.path.insert(0, sys.argv[4])
from bench_large import PeakMemory, cholmod_blas, make_data, make_floor, make_model
import cvxupdate as cu
kind, p, what, n, max_iter = sys.argv[1], int(sys.argv[2]), sys.argv[3], float(sys.argv[5]), int(sys.argv[6])
model = make_model(kind, n, p)
data, exact = make_data(model, int(sys.argv[7]), 10)
if what == "floor":
    floor, _ = make_floor(model, data)
    times = []
    for _ in range(3):
        start = time.perf_counter()
        floor()
        times.append(time.perf_counter() - start)
    print(json.dumps({"time": sorted(times)[1], "blas": cholmod_blas()}))
else:
    with warnings.catch_warnings(), PeakMemory() as memory:
        warnings.simplefilter("ignore")
        start = time.perf_counter()
        result = cu.update(model, data, reduction="dynamic", max_iter=max_iter)
        elapsed = time.perf_counter() - start
    print(json.dumps({
        "time": elapsed, "error": float(np.abs(result.theta / exact - 1).max()), "steps": len(result.history),
        "subspaces": len(result.details.get("subspace", ())), "converged": bool(result.converged), "file": cu.__file__,
        # which elimination ran (trees before elimination="auto" ran the subspace path alone)
        "elimination": result.details.get("elimination", "subspace"),
        "memory_limited": bool(result.details.get("memory_limited", False)),
        "peak": memory.mib / 1024,
    }))
"""


def run(tree: Path, kind: str, p: int, what: str, n: float = 1e5, max_iter: int = 50, test_dofs: int = 300) -> dict:
    """One measurement in a fresh process that imports cvxupdate from ``tree``."""
    env = dict(os.environ, PYTHONPATH=str(tree), NUMPY_MADVISE_HUGEPAGE="0")
    benchmarks = str(Path(__file__).resolve().parent)
    done = subprocess.run(
        [sys.executable, "-c", CHILD, kind, str(p), what, benchmarks, str(n), str(max_iter), str(test_dofs)],
        env=env,
        capture_output=True,
        text=True,
        cwd="/",
        check=True,
    )
    result = json.loads(done.stdout.strip().splitlines()[-1])
    if what != "floor" and not result["file"].startswith(str(tree)):
        raise RuntimeError(f"{tree}: imported cvxupdate from {result['file']}")
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trees", type=Path, nargs="+", help="checkouts, oldest first")
    parser.add_argument("--repeat", type=int, default=1, help="runs of each revision per case (median)")
    parser.add_argument(
        "--case", action="append", default=None, metavar="KIND:P", help="only this case, e.g. truss:100 (repeatable)"
    )
    parser.add_argument("--dofs", type=float, default=1e5, help="model size (bench_large.make_model's n)")
    parser.add_argument("--max-iter", type=int, default=50, help="the exact path's max_iter (1: its start alone)")
    parser.add_argument("--test-dofs", type=int, default=300, help="measured DOFs (bench_large.make_data's r)")
    args = parser.parse_args()
    cases = CASES if args.case is None else tuple((kind, int(p)) for kind, p in (c.split(":") for c in args.case))
    trees = [tree.resolve() for tree in args.trees]
    for number, tree in enumerate(trees, 1):
        print(f"{number}: {tree}")
    columns = "s | / floor | err | steps (subspaces, or elimination) | peak GiB"
    print("\n| model | p | floor s | " + " | ".join(f"{n} {columns}" for n in range(1, len(trees) + 1)) + " |")
    print("|---|---|---|" + "---|---|---|---|---|" * len(trees))
    for kind, p in cases:
        measured = run(trees[-1], kind, p, "floor", args.dofs, test_dofs=args.test_dofs)
        floor = measured["time"]
        blas = measured["blas"]
        runs: dict[Path, list[dict]] = {tree: [] for tree in trees}
        for _ in range(args.repeat):
            for tree in trees:
                runs[tree].append(run(tree, kind, p, "exact", args.dofs, args.max_iter, args.test_dofs))
        cells = []
        for tree in trees:
            time_ = statistics.median(r["time"] for r in runs[tree])
            last = runs[tree][-1]
            flag = "" if last["converged"] else ", not converged"
            flag += ", memory-limited" if last.get("memory_limited") else ""
            ran = last.get("elimination") if last.get("elimination") in ("direct", "iterative") else last["subspaces"]
            cells.append(
                f"{time_:.1f} | {time_ / floor:.1f} | {last['error']:.1e} | {last['steps']} ({ran}{flag})"
                f" | {max(r['peak'] for r in runs[tree]):.2f}"
            )
        print(f"| {kind} | {p} | {floor:.2f} | " + " | ".join(cells) + " |", flush=True)
    print(f"\nCHOLMOD's BLAS (in the floor's process): {blas}")


if __name__ == "__main__":
    main()
