"""First touch of a fresh large numpy array with numpy's huge-page advice on and off.

numpy advises transparent huge pages (madvise) on large arrays; where the kernel
compacts memory on the first touch (THP defrag=madvise), filling a fresh array can
be many times slower. Each setting runs in its own fresh process, alternating,
``--repeat`` times; the report gives the median seconds of each and their ratio.

Run:  python benchmarks/bench_huge_pages.py [--gib 2.2] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys

from common import transparent_huge_pages

FILL = (
    "import time, numpy as np; t = time.perf_counter(); a = np.empty({n}); a.fill(1.0); print(time.perf_counter() - t)"
)


def first_touch(gib: float, advise: bool) -> float:
    env = dict(os.environ, NUMPY_MADVISE_HUGEPAGE="1" if advise else "0")
    code = FILL.format(n=int(gib * 2**30 / 8))
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    return float(done.stdout.strip())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gib", type=float, default=2.2, help="array size (2.2 GiB: T at 10^6 DOF, r = 300)")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    times: dict[bool, list[float]] = {True: [], False: []}
    for _ in range(args.repeat):
        for advise in (True, False):
            times[advise].append(first_touch(args.gib, advise))
    on, off = statistics.median(times[True]), statistics.median(times[False])
    print(
        f"fill a fresh {args.gib} GiB array, medians of {args.repeat} fresh processes; THP: {transparent_huge_pages()}"
    )
    print(f"huge-page advice on : {on:.2f} s  ({', '.join(f'{t:.2f}' for t in times[True])})")
    print(f"huge-page advice off: {off:.2f} s  ({', '.join(f'{t:.2f}' for t in times[False])})")
    print(f"on / off: {on / off:.1f}")


if __name__ == "__main__":
    main()
